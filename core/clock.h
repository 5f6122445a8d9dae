// Wall-clock intervals for the figures the engine reports (build and render stats).
#pragma once

#include <chrono>

namespace dermis {

inline double secondsSince(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

} // namespace dermis
