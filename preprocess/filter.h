// Normalised Gaussian blurs of vector fields over texture charts: the one
// filter behind the synthetic route (profile convolution) and the
// low-frequency fusion. Weights come only from valid texels of the same chart,
// so nothing bleeds across UV seams or into holes.
#pragma once

#include "normalmap.h"

#include <vector>

namespace dermis {

// Half of a symmetric Gaussian kernel, taps 0..radius, each the Gaussian
// integrated over its texel (point samples alias when sigma < 1 texel; this
// adds a texel's variance of 1/12). Sums to 1 over the full kernel. sigma <= 0
// gives the identity {1}; the radius is at most `maxRadius` taps.
std::vector<float> gaussianKernel(float sigma, int maxRadius = 1 << 16);

// Normalised convolution of a sanitised normal field (see sanitizeNormals):
//   out(x) = sum_y G(x - y) w(y) f(y) / sum_y G(x - y) w(y)
// with w(y) = 1 where f(y) is a valid normal (see isValidNormal) and y is in
// x's chart, else 0. `charts` may be null (one chart covering the image).
// Texels with no support, and empty texels (chart -1), get (0,0,0) and
// coverage 0. `coverage`, if given, receives sum G w per texel.
// Cost: each chart is filtered inside its bounding box, separably.
Image blurPerChart(const Image& field, const ChartMap* charts, float sigma,
                   std::vector<float>* coverage = nullptr);

} // namespace dermis
