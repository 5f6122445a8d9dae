# libFuzzer targets, configured only with -DDERMIS_FUZZ=ON (clang; the root CMakeLists builds the
# whole project with AddressSanitizer, UndefinedBehaviorSanitizer and libFuzzer's coverage
# instrumentation). tools/fuzz.sh builds and runs them.
#
# Each target's body is dermisFuzzOne<Target>() in <target>_fuzz.cpp; fuzz_main.cpp only wraps it
# in LLVMFuzzerTestOneInput, so tests/fuzz_regressions replays the committed inputs through the
# same code without libFuzzer.

# Debian ships tinygltf as an uninstrumented shared library, so the fuzzer would get no coverage
# feedback from inside the parser. The implementation of the same header is compiled here, with
# the instrumentation; its definitions take precedence over the shared library's at link time.
add_library(dermis_fuzz_tinygltf OBJECT tinygltf_impl.cpp)
target_link_libraries(dermis_fuzz_tinygltf PRIVATE TinyGLTF::TinyGLTF)
target_compile_options(dermis_fuzz_tinygltf PRIVATE -w) # third-party code

set(DERMIS_FUZZ_TARGETS gltf Gltf imageset Imageset scene Scene)
while(DERMIS_FUZZ_TARGETS)
  list(POP_FRONT DERMIS_FUZZ_TARGETS name entry)
  add_executable(fuzz_${name} fuzz_main.cpp ${name}_fuzz.cpp fuzz_common.cpp)
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_SOURCE_DIR})
  target_compile_definitions(fuzz_${name} PRIVATE DERMIS_FUZZ_ENTRY=dermisFuzzOne${entry}
    DERMIS_OCIO_CONFIG_PATH="${DERMIS_OCIO_CONFIG_DIR}/config.ocio")
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${name} PRIVATE dermis_render dermis_preprocess)
  if(name STREQUAL "gltf")
    target_link_libraries(fuzz_${name} PRIVATE dermis_fuzz_tinygltf)
  endif()
endwhile()

# The Hydra plugin's USD-free translation layer (no OpenUSD needed).
include(${CMAKE_SOURCE_DIR}/plugin/translate.cmake)
add_executable(fuzz_translate fuzz_main.cpp translate_fuzz.cpp fuzz_common.cpp)
target_include_directories(fuzz_translate PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(fuzz_translate PRIVATE DERMIS_FUZZ_ENTRY=dermisFuzzOneTranslate
  DERMIS_OCIO_CONFIG_PATH="${DERMIS_OCIO_CONFIG_DIR}/config.ocio")
target_link_options(fuzz_translate PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_translate PRIVATE dermis_translate dermis_render dermis_preprocess)
