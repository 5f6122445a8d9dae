// Image error metrics for golden tests and the time-against-error benchmarks.
#pragma once

#include "image.h"

#include <cstdint>
#include <vector>

namespace dermis {

// Root-mean-square difference over the channels both images have (same size
// expected; a non-finite difference counts as 1e15). `diff`, when given,
// receives |a - b| per channel.
double rmse(const Image& a, const Image& b, Image* diff = nullptr);

// Relative MSE against a reference: mean over pixels and channels of
// (I - R)^2 / (R^2 + 0.01). Pixels where `mask` is 0 are left out (a mask of
// width * height bytes, or empty for every pixel). A non-finite I counts as an
// error of 1e15 per channel.
double relMse(const Image& image, const Image& reference, const std::vector<uint8_t>& mask = {});

} // namespace dermis
