add_library(dermis_render STATIC subdiv.cpp lights.cpp world.cpp camera.cpp film.cpp renderer.cpp
  gltf_loader.cpp output.cpp framing.cpp primitives.cpp subsurface.cpp dipole.cpp dipole_cache.cpp
  geometry_cache.cpp)
target_link_libraries(dermis_render PUBLIC dermis_shading dermis_core embree OpenSubdiv::osdCPU
  TBB::tbb PRIVATE TinyGLTF::TinyGLTF)
