# The Hydra plugin, the schema and dermis-hdrender: only where OpenUSD was found.
if(NOT DERMIS_HAVE_USD)
  return()
endif()

# The demo asset's .usda (the README's authoring pattern), written by `dermis demo`.
set(_demo ${CMAKE_CURRENT_BINARY_DIR}/demo)
add_test(NAME plugin_demo_asset COMMAND dermis demo -o ${_demo} --spp 1 --width 16 --height 16 --quiet)
set_tests_properties(plugin_demo_asset PROPERTIES FIXTURES_SETUP demo_asset
  ENVIRONMENT "DERMIS_TEXTURE_CACHE=${CMAKE_CURRENT_BINARY_DIR}/texture-cache")

dermis_add_test(test_plugin SOURCES test_schema.cpp test_hdrender.cpp
  LIBS dermis_core usdShade usdGeom usd sdf plug tf vt gf LABELS plugin FIXTURES demo_asset
  # USD's plugin registry may start before a test body runs: the path must be there first.
  ENVIRONMENT "PXR_PLUGINPATH_NAME=${DERMIS_PLUGIN_DIR}")
target_compile_definitions(test_plugin PRIVATE
  DERMIS_PLUGIN_DIR="${DERMIS_PLUGIN_DIR}"
  DERMIS_HDRENDER="$<TARGET_FILE:dermis-hdrender>"
  DERMIS_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenes"
  DERMIS_EXAMPLES_DIR="${_demo}"
  DERMIS_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/out")
target_compile_options(test_plugin PRIVATE -Wno-deprecated) # pxr's <ext/hash_map>, as in plugin/
set_target_properties(test_plugin PROPERTIES BUILD_RPATH "${pxr_DIR}/lib")
add_dependencies(test_plugin hdDermis dermis-hdrender)
