# The Hydra plugin, the schema and dermis-hdrender: only where OpenUSD was found.
if(NOT DERMIS_HAVE_USD)
  return()
endif()

dermis_add_test(test_plugin SOURCES test_schema.cpp test_hdrender.cpp
  LIBS dermis_core usdShade usdGeom usd sdf plug tf vt gf LABELS plugin)
target_compile_definitions(test_plugin PRIVATE
  DERMIS_PLUGIN_DIR="${DERMIS_PLUGIN_DIR}"
  DERMIS_HDRENDER="$<TARGET_FILE:dermis-hdrender>"
  DERMIS_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenes"
  DERMIS_EXAMPLES_DIR="${CMAKE_SOURCE_DIR}/usd_schemas/examples"
  DERMIS_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/out")
target_compile_options(test_plugin PRIVATE -Wno-deprecated) # pxr's <ext/hash_map>, as in plugin/
set_target_properties(test_plugin PROPERTIES BUILD_RPATH "${pxr_DIR}/lib")
add_dependencies(test_plugin hdDermis dermis-hdrender)
