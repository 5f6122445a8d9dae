# Replays every committed fuzz input (fuzz/regressions/<target>/, then the seed corpora
# fuzz/corpus/<target>/) through the fuzz targets' bodies, built here without libFuzzer.
set(_fuzz ${CMAKE_SOURCE_DIR}/fuzz)
include(${CMAKE_SOURCE_DIR}/plugin/translate.cmake)
dermis_add_test(test_fuzz_regressions
  SOURCES test_fuzz_regressions.cpp ${_fuzz}/fuzz_common.cpp ${_fuzz}/gltf_fuzz.cpp
    ${_fuzz}/imageset_fuzz.cpp ${_fuzz}/scene_fuzz.cpp ${_fuzz}/translate_fuzz.cpp
  LIBS dermis_translate dermis_render dermis_preprocess
  LABELS fuzz)
target_include_directories(test_fuzz_regressions PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(test_fuzz_regressions PRIVATE DERMIS_FUZZ_DIR="${_fuzz}"
  DERMIS_OCIO_CONFIG_PATH="${DERMIS_OCIO_CONFIG_DIR}/config.ocio")
