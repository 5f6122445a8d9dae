dermis_add_test(test_shading SOURCES test_bsdf.cpp test_color.cpp test_texture.cpp test_packed_texture.cpp LIBS dermis_shading)
