# The Hydra plugin's USD-free translation layer: builds and runs without OpenUSD.
include(${CMAKE_SOURCE_DIR}/plugin/translate.cmake)
dermis_add_test(test_translate SOURCES test_translate.cpp test_implicit.cpp LIBS dermis_translate LABELS translate)
