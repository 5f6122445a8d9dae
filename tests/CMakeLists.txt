find_package(GTest REQUIRED)

# dermis_add_test(NAME SOURCES a.cpp b.cpp LIBS lib1 lib2 [LABELS l])
# One GoogleTest executable per module; each test case is registered with ctest.
function(dermis_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS;FIXTURES;ENVIRONMENT" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    DERMIS_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    DERMIS_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared")
  include(GoogleTest)
  # The environment goes through `cmake -E env` as the tests' launcher: gtest_discover_tests
  # would split an ENVIRONMENT list into separate property names (only the first survived).
  set(_env OCIO= DERMIS_OCIO_CONFIG=${DERMIS_OCIO_CONFIG_DIR}/config.ocio
    DERMIS_TEXTURE_CACHE=${CMAKE_CURRENT_BINARY_DIR}/texture-cache ${T_ENVIRONMENT})
  set_target_properties(${name} PROPERTIES CROSSCOMPILING_EMULATOR "${CMAKE_COMMAND};-E;env;${_env}")
  set(_props "")
  if(T_LABELS)
    list(APPEND _props LABELS "${T_LABELS}")
  endif()
  if(T_FIXTURES)
    list(APPEND _props FIXTURES_REQUIRED "${T_FIXTURES}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${_props})
endfunction()

file(GLOB _test_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(_d ${_test_dirs})
  if(IS_DIRECTORY ${_d} AND EXISTS ${_d}/CMakeLists.txt)
    add_subdirectory(${_d})
  endif()
endforeach()
