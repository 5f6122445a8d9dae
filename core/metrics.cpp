#include "metrics.h"

#include <algorithm>
#include <cmath>

namespace dermis {

namespace {
constexpr double kNonFiniteError = 1e30; // squared: 1e15 per channel
}

double rmse(const Image& a, const Image& b, Image* diff) {
    const int c = std::min(a.channels, b.channels);
    const int w = std::min(a.width, b.width), h = std::min(a.height, b.height);
    if (diff) *diff = Image(w, h, c);
    double sum = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int k = 0; k < c; ++k) {
                const double d = double(a.at(x, y)[k]) - double(b.at(x, y)[k]);
                if (diff) diff->at(x, y)[k] = float(std::abs(d));
                sum += std::isfinite(d) ? d * d : kNonFiniteError;
            }
    return std::sqrt(sum / std::max(1.0, double(w) * h * c));
}

double relMse(const Image& image, const Image& ref, const std::vector<uint8_t>& mask) {
    const int c = std::min(image.channels, ref.channels);
    const int w = std::min(image.width, ref.width), h = std::min(image.height, ref.height);
    const bool masked = mask.size() == size_t(ref.width) * size_t(ref.height);
    double sum = 0;
    size_t n = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (masked && !mask[size_t(y) * ref.width + x]) continue;
            for (int k = 0; k < c; ++k) {
                const double r = ref.at(x, y)[k], d = double(image.at(x, y)[k]) - r;
                sum += std::isfinite(d) ? d * d / (r * r + 0.01) : kNonFiniteError;
                ++n;
            }
        }
    return n ? sum / double(n) : 0.0;
}

} // namespace dermis
