dermis_add_test(test_render
  SOURCES test_subdiv.cpp test_displacement.cpp test_gltf.cpp test_analytic.cpp test_robustness.cpp test_skin_modes.cpp test_golden.cpp
    test_subsurface.cpp test_dipole.cpp test_hybrid.cpp test_walk_profile.cpp test_geometry_cache.cpp test_tiles.cpp test_coherent.cpp test_face_materials.cpp test_light_linking.cpp test_primvars.cpp
  LIBS dermis_render dermis_preprocess)
target_include_directories(test_render PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(test_render PRIVATE DERMIS_GOLDEN_DIR="${CMAKE_CURRENT_SOURCE_DIR}/golden")

# The CLI's exit codes and messages on bad input (more in test_cli.cpp).
dermis_add_test(test_render_cli SOURCES test_cli.cpp LIBS dermis_render)
target_include_directories(test_render_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_definitions(test_render_cli PRIVATE DERMIS_EXE="$<TARGET_FILE:dermis>")
add_dependencies(test_render_cli dermis)
add_test(NAME cli_missing_scene COMMAND dermis render /nonexistent/scene.gltf -o ${CMAKE_CURRENT_BINARY_DIR}/x.png)
set_tests_properties(cli_missing_scene PROPERTIES WILL_FAIL TRUE)
add_test(NAME cli_missing_scene_message COMMAND dermis render /nonexistent/scene.gltf -o x.png)
set_tests_properties(cli_missing_scene_message PROPERTIES PASS_REGULAR_EXPRESSION "/nonexistent/scene.gltf': file not found")
add_test(NAME cli_demo_small COMMAND dermis demo --scene patch -o ${CMAKE_CURRENT_BINARY_DIR}/demo --spp 2 --width 64 --height 64 --quiet)
set_tests_properties(cli_demo_small PROPERTIES ENVIRONMENT "DERMIS_TEXTURE_CACHE=${CMAKE_CURRENT_BINARY_DIR}/texcache")
