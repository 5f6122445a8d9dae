add_library(dermis_core STATIC content_hash.cpp log.cpp image.cpp memory.cpp metrics.cpp plot.cpp rng.cpp sampling.cpp text.cpp)
target_include_directories(dermis_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(dermis_core PUBLIC OpenImageIO::OpenImageIO TBB::tbb Threads::Threads)
