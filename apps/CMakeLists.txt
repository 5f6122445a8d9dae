add_library(dermis_cli STATIC cli_common.cpp demo_scene.cpp)
target_include_directories(dermis_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(dermis_cli PUBLIC dermis_render dermis_preprocess)

add_executable(dermis dermis_main.cpp)
target_link_libraries(dermis PRIVATE dermis_cli)
install(TARGETS dermis RUNTIME DESTINATION bin)
