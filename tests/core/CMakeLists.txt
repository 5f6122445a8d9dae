dermis_add_test(test_core SOURCES test_image.cpp test_math.cpp test_metrics.cpp test_sampling.cpp LIBS dermis_core)
