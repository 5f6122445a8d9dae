dermis_add_test(test_core SOURCES test_math.cpp test_sampling.cpp LIBS dermis_core)
