# The Hydra plugin, the schema and dermis-hdrender: only where OpenUSD was found.
if(NOT DERMIS_HAVE_USD)
  return()
endif()

# usdrecord comes with OpenUSD's Python tools (an install without Python has none).
set(_usdrecord "")
if(EXISTS "${pxr_DIR}/bin/usdrecord")
  set(_usdrecord "${pxr_DIR}/bin/usdrecord")
endif()

# The demo asset's .usda (the README's authoring pattern), written by `dermis demo --scene patch`.
set(_demo ${CMAKE_CURRENT_BINARY_DIR}/demo)
add_test(NAME plugin_demo_asset COMMAND dermis demo --scene patch -o ${_demo} --spp 1 --width 16 --height 16 --quiet)
set_tests_properties(plugin_demo_asset PROPERTIES FIXTURES_SETUP demo_asset
  ENVIRONMENT "DERMIS_TEXTURE_CACHE=${CMAKE_CURRENT_BINARY_DIR}/texture-cache")

# A URI resolver (dermistest:NAME) as a pipeline's own is, for the tests of textures read
# through Ar: a plugin of its own, found through PXR_PLUGINPATH_NAME beside the delegate's.
set(_resolver_dir ${CMAKE_CURRENT_BINARY_DIR}/test-resolver)
add_library(dermisTestUriResolver SHARED resolver/uriResolver.cpp)
target_link_libraries(dermisTestUriResolver PRIVATE ar tf)
target_compile_definitions(dermisTestUriResolver PRIVATE MFB_PACKAGE_NAME=dermisTestUriResolver
  MFB_ALT_PACKAGE_NAME=dermisTestUriResolver)
target_compile_options(dermisTestUriResolver PRIVATE -Wno-deprecated)
set_target_properties(dermisTestUriResolver PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${_resolver_dir}
  BUILD_RPATH "${pxr_DIR}/lib")
set(_resolver_lib dermisTestUriResolver.so)
configure_file(resolver/plugInfo.json.in ${_resolver_dir}/plugInfo.json @ONLY)

dermis_add_test(test_plugin
  SOURCES test_schema.cpp test_hdrender.cpp test_golden.cpp test_subsets.cpp test_implicit.cpp
  test_render_settings.cpp
  LIBS hdDermisProducts dermis_render usdShade usdGeom usd hd sdf plug tf vt gf LABELS plugin FIXTURES demo_asset
  # USD's plugin registry may start before a test body runs: the path must be there first.
  # Under the sanitizers, full stacks for allocations, so that OpenUSD's never-freed registry
  # entries (allocated inside libstdc++, whose frames have no frame pointers) match the
  # libusd_ suppression in tools/lsan.supp; the other options are tools/test.sh's.
  # Stages freed synchronously: OpenUSD's detached destroy tasks otherwise race the process's
  # exit and abort it now and then after every test has passed (as dermis-hdrender's main says).
  ENVIRONMENT "PXR_PLUGINPATH_NAME=${DERMIS_PLUGIN_DIR}" "WORK_SYNCHRONIZE_ASYNC_DESTROY_CALLS=1"
    "ASAN_OPTIONS=abort_on_error=1:detect_leaks=1:fast_unwind_on_malloc=0")
target_compile_definitions(test_plugin PRIVATE
  DERMIS_PLUGIN_DIR="${DERMIS_PLUGIN_DIR}"
  DERMIS_HDRENDER="$<TARGET_FILE:dermis-hdrender>"
  DERMIS_EXE="$<TARGET_FILE:dermis>"
  DERMIS_SCENES_DIR="${CMAKE_CURRENT_SOURCE_DIR}/scenes"
  DERMIS_EXAMPLES_DIR="${_demo}"
  DERMIS_TEST_OUT="${CMAKE_CURRENT_BINARY_DIR}/out"
  DERMIS_PLUGIN_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden"
  DERMIS_USDRECORD="${_usdrecord}"
  DERMIS_USD_PYTHONPATH="${pxr_DIR}/lib/python"
  DERMIS_TEST_RESOLVER_DIR="${_resolver_dir}")
if(DERMIS_SANITIZE)
  target_compile_definitions(test_plugin PRIVATE DERMIS_SANITIZED=1)
endif()
target_compile_options(test_plugin PRIVATE -Wno-deprecated) # pxr's <ext/hash_map>, as in plugin/
set_target_properties(test_plugin PROPERTIES BUILD_RPATH "${pxr_DIR}/lib")
add_dependencies(test_plugin hdDermis dermis-hdrender dermis dermisTestUriResolver)

# usdview with the plugin under Xvfb: a screenshot of its viewport, checked by the script.
find_program(DERMIS_XVFB_RUN xvfb-run)
if(EXISTS "${pxr_DIR}/bin/testusdview" AND DERMIS_XVFB_RUN AND NOT DERMIS_SANITIZE)
  add_test(NAME usdview_screenshot
    COMMAND ${DERMIS_XVFB_RUN} -a -s "-screen 0 1280x1024x24"
      ${pxr_DIR}/bin/testusdview --testScript ${CMAKE_CURRENT_SOURCE_DIR}/usdview_screenshot.py
      --renderer Dermis ${CMAKE_CURRENT_SOURCE_DIR}/scenes/light_dome.usda)
  set_tests_properties(usdview_screenshot PROPERTIES LABELS plugin TIMEOUT 300
    ENVIRONMENT "PXR_PLUGINPATH_NAME=${DERMIS_PLUGIN_DIR};WORK_SYNCHRONIZE_ASYNC_DESTROY_CALLS=1;PYTHONPATH=${pxr_DIR}/lib/python;DERMIS_USDVIEW_SHOT=${CMAKE_CURRENT_BINARY_DIR}/out/usdview_screenshot.png;DERMIS_OCIO_CONFIG=${DERMIS_OCIO_CONFIG_DIR}/config.ocio")
else()
  message(STATUS "Dermis: usdview screenshot test skipped (needs testusdview, xvfb-run and a build without sanitizers)")
endif()

# `cmake --install` lays out the delegate and the schema so that one PXR_PLUGINPATH_NAME entry
# finds both: render through the installed delegate, and find the installed schema files.
set(_prefix ${CMAKE_CURRENT_BINARY_DIR}/install-test)
add_test(NAME install_layout COMMAND sh -c
  "rm -rf '${_prefix}' && '${CMAKE_COMMAND}' --install '${CMAKE_BINARY_DIR}' --prefix '${_prefix}' > /dev/null && test -f '${_prefix}/plugin/usd/dermisSchemas/resources/generatedSchema.usda' && PXR_PLUGINPATH_NAME='${_prefix}/plugin/usd' '${_prefix}/bin/dermis-hdrender' '${CMAKE_CURRENT_SOURCE_DIR}/scenes/light_dome.usda' -o '${_prefix}/out.exr' --width 16 --height 12 --spp 1")
set_tests_properties(install_layout PROPERTIES LABELS plugin)
