add_library(dermis_shading STATIC color.cpp texture.cpp packed_texture.cpp bsdf.cpp material.cpp)
target_link_libraries(dermis_shading PUBLIC dermis_core PkgConfig::OCIO OpenImageIO::OpenImageIO TBB::tbb)
target_compile_definitions(dermis_shading PRIVATE
  DERMIS_OCIO_DEFAULT_CONFIG="${DERMIS_OCIO_CONFIG_DIR}/config.ocio"
  DERMIS_OCIO_INSTALLED_CONFIG="${CMAKE_INSTALL_PREFIX}/${DERMIS_INSTALL_DATADIR}/ocio/config.ocio")
install(FILES ocio/config.ocio DESTINATION ${DERMIS_INSTALL_DATADIR}/ocio)
