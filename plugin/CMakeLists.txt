# hdDermis: the Hydra render delegate, a shared library that USD's Plug system
# loads; the codeless DermisSkinAPI schema resources; dermis-hdrender.
#
# The build tree lays files out as the install does (<dir>/plugin/usd/...), so
# one PXR_PLUGINPATH_NAME entry, <build>/plugin/usd or <prefix>/plugin/usd,
# finds both the delegate and the schema:
#   plugin/usd/plugInfo.json                      {"Includes": ["*/resources/"]}
#   plugin/usd/hdDermis.so
#   plugin/usd/hdDermis/resources/plugInfo.json
#   plugin/usd/dermisSchemas/resources/{plugInfo.json,generatedSchema.usda,schema.usda}
include(${CMAKE_CURRENT_SOURCE_DIR}/translate.cmake)

set(DERMIS_PLUGIN_DIR ${CMAKE_BINARY_DIR}/plugin/usd CACHE INTERNAL "build-tree plugin folder")
set(_plugin_install_dir plugin/usd)
set(_pxr_lib_dir ${pxr_DIR}/lib)

# Render products as the delegate's own pass and dermis-hdrender --settings both make them.
add_library(hdDermisProducts STATIC products.cpp)
target_link_libraries(hdDermisProducts PUBLIC dermis_translate dermis_render hd cameraUtil tf)
target_compile_options(hdDermisProducts PRIVATE -Wno-deprecated)
set_target_properties(hdDermisProducts PROPERTIES CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

add_library(hdDermis SHARED
  assetFile.cpp convert.cpp instancer.cpp light.cpp material.cpp mesh.cpp renderBuffer.cpp renderDelegate.cpp
  renderer.cpp rendererPlugin.cpp renderParam.cpp renderPass.cpp renderSettings.cpp
  sceneIndexPlugins.cpp)
target_link_libraries(hdDermis PRIVATE hdDermisProducts dermis_translate dermis_render dermis_shading dermis_core
  hd hdsi hf cameraUtil geomUtil pxOsd ar sdf tf vt gf plug work)
# TF_REGISTRY_FUNCTION and PLUG_THIS_PLUGIN use these; they must match plugInfo's "Name".
target_compile_definitions(hdDermis PRIVATE
  MFB_PACKAGE_NAME=hdDermis MFB_ALT_PACKAGE_NAME=hdDermis MFB_PACKAGE_MODULE=HdDermis)
# pxr's TfHashMap includes <ext/hash_map>, whose #warning no -isystem hides
# (OpenUSD's own build also uses -Wno-deprecated).
target_compile_options(hdDermis PRIVATE -Wno-deprecated)
# Only the plugin's registration is needed from outside: keep the engine's
# symbols (static libraries) private, so that a host linking its own copy of
# the engine (dermis-hdrender) cannot interpose on them.
set_target_properties(hdDermis PROPERTIES
  PREFIX ""
  LIBRARY_OUTPUT_DIRECTORY ${DERMIS_PLUGIN_DIR}
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON
  BUILD_RPATH "${_pxr_lib_dir}"
  INSTALL_RPATH "${_pxr_lib_dir}")
target_link_options(hdDermis PRIVATE -Wl,--exclude-libs,ALL -Wl,--no-undefined)

# plugInfo files, identical in the build tree and the install.
set(PLUG_INFO_ROOT "..")
set(PLUG_INFO_RESOURCE_PATH "resources")
set(PLUG_INFO_LIBRARY_PATH "../hdDermis.so")
configure_file(plugInfo.json.in ${DERMIS_PLUGIN_DIR}/hdDermis/resources/plugInfo.json @ONLY)
configure_file(${CMAKE_SOURCE_DIR}/pluginInfo.json ${DERMIS_PLUGIN_DIR}/plugInfo.json COPYONLY)
set(PLUG_INFO_LIBRARY_PATH "")
set(_schema_dir ${CMAKE_SOURCE_DIR}/usd_schemas)
configure_file(${_schema_dir}/plugInfo.json ${DERMIS_PLUGIN_DIR}/dermisSchemas/resources/plugInfo.json @ONLY)
configure_file(${_schema_dir}/generatedSchema.usda ${DERMIS_PLUGIN_DIR}/dermisSchemas/resources/generatedSchema.usda COPYONLY)
configure_file(${_schema_dir}/schema.usda ${DERMIS_PLUGIN_DIR}/dermisSchemas/resources/schema.usda COPYONLY)

install(TARGETS hdDermis LIBRARY DESTINATION ${_plugin_install_dir})
install(FILES ${DERMIS_PLUGIN_DIR}/plugInfo.json DESTINATION ${_plugin_install_dir})
install(DIRECTORY ${DERMIS_PLUGIN_DIR}/hdDermis ${DERMIS_PLUGIN_DIR}/dermisSchemas
  DESTINATION ${_plugin_install_dir})

# dermis-hdrender: headless Hydra rendering (no GL, no hdx).
add_executable(dermis-hdrender ${CMAKE_SOURCE_DIR}/apps/dermis_hdrender.cpp)
target_link_libraries(dermis-hdrender PRIVATE hdDermisProducts dermis_cli dermis_render
  usdImaging usdRender usdGeom usd sdf hd hdsi hf cameraUtil tf vt gf)
target_compile_options(dermis-hdrender PRIVATE -Wno-deprecated)
set_target_properties(dermis-hdrender PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin
  BUILD_RPATH "${_pxr_lib_dir}"
  INSTALL_RPATH "${_pxr_lib_dir}")
install(TARGETS dermis-hdrender RUNTIME DESTINATION bin)
