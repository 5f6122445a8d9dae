# dermis_translate: the USD-free translation layer of the Hydra plugin
# (plugin/translate.h). It is defined apart from plugin/CMakeLists.txt so that
# its tests (tests/translate) build where OpenUSD is absent; whichever of the
# plugin or the tests comes first defines it.
if(NOT TARGET dermis_translate)
  add_library(dermis_translate STATIC ${CMAKE_CURRENT_LIST_DIR}/translate.cpp)
  target_link_libraries(dermis_translate PUBLIC dermis_render)
  set_target_properties(dermis_translate PROPERTIES POSITION_INDEPENDENT_CODE ON)
endif()
