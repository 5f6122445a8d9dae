#include "filter.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <climits>
#include <cmath>
#include <map>

namespace dermis {

std::vector<float> gaussianKernel(float sigma, int maxRadius) {
    if (!(sigma > 0.0f) || !std::isfinite(sigma)) return {1.0f};
    // 4 sigma keeps all but 6e-5 of the weight.
    const int radius =
        int(std::min(double(std::max(1, maxRadius)), std::ceil(4.0 * double(sigma))));
    const double s = 1.0 / (std::sqrt(2.0) * double(sigma));
    std::vector<double> k(size_t(radius) + 1);
    double sum = 0.0;
    for (int j = 0; j <= radius; ++j) {
        k[j] = 0.5 * (std::erf((j + 0.5) * s) - std::erf((j - 0.5) * s));
        sum += j == 0 ? k[j] : 2.0 * k[j];
    }
    std::vector<float> out(k.size());
    for (size_t j = 0; j < k.size(); ++j)
        out[j] = float(k[j] / sum);
    return out;
}

namespace {

struct Box {
    int x0 = INT_MAX, y0 = INT_MAX, x1 = -1, y1 = -1; // inclusive
};

// Filters one chart inside its bounding box. Buffers hold (w fx, w fy, w fz, w) per texel.
void blurChart(const Image& field, const ChartMap* charts, int id, const Box& box,
               const std::vector<float>& k, Image& out, std::vector<float>& cov) {
    const int rw = box.x1 - box.x0 + 1, rh = box.y1 - box.y0 + 1;
    const int r = int(k.size()) - 1;
    auto inChart = [&](int x, int y) { return !charts || charts->at(x, y) == id; };
    std::vector<float> in(size_t(rw) * rh * 4, 0.0f), tmp(in.size(), 0.0f);
    for (int y = 0; y < rh; ++y)
        for (int x = 0; x < rw; ++x) {
            const Vec3 f = field.rgb(box.x0 + x, box.y0 + y);
            if (!inChart(box.x0 + x, box.y0 + y) || !isValidNormal(f)) continue;
            float* p = &in[(size_t(y) * rw + x) * 4];
            p[0] = f.x, p[1] = f.y, p[2] = f.z, p[3] = 1.0f;
        }
    // Horizontal pass: each offset j is a contiguous saxpy over the row, which vectorises.
    tbb::parallel_for(tbb::blocked_range<int>(0, rh), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y) {
            const float* src = &in[size_t(y) * rw * 4];
            float* dst = &tmp[size_t(y) * rw * 4];
            for (int j = -std::min(r, rw - 1); j <= std::min(r, rw - 1); ++j) {
                const float kj = k[std::abs(j)];
                const int xa = std::max(0, -j), xb = std::min(rw, rw - j);
                const float* s = src + size_t(xa + j) * 4;
                float* d = dst + size_t(xa) * 4;
                for (int i = 0; i < (xb - xa) * 4; ++i)
                    d[i] += kj * s[i];
            }
        }
    });
    // Vertical pass, row by row for the same reason; writes only this chart's texels.
    tbb::parallel_for(tbb::blocked_range<int>(0, rh), [&](const tbb::blocked_range<int>& rows) {
        std::vector<float> acc(size_t(rw) * 4);
        for (int y = rows.begin(); y < rows.end(); ++y) {
            std::fill(acc.begin(), acc.end(), 0.0f);
            for (int yy = std::max(0, y - r); yy <= std::min(rh - 1, y + r); ++yy) {
                const float kj = k[std::abs(yy - y)];
                const float* s = &tmp[size_t(yy) * rw * 4];
                for (int i = 0; i < rw * 4; ++i)
                    acc[i] += kj * s[i];
            }
            for (int x = 0; x < rw; ++x) {
                const int gx = box.x0 + x, gy = box.y0 + y;
                if (!inChart(gx, gy)) continue;
                const float* a = &acc[size_t(x) * 4];
                const float w = a[3];
                cov[size_t(gy) * out.width + gx] = w;
                out.setRgb(gx, gy, w > 1e-20f ? Vec3(a[0], a[1], a[2]) / w : Vec3(0));
            }
        }
    });
}

} // namespace

Image blurPerChart(const Image& field, const ChartMap* charts, float sigma,
                   std::vector<float>* coverage) {
    const int w = field.width, h = field.height;
    Image out(w, h, 3);
    std::vector<float> cov(size_t(std::max(0, w)) * std::max(0, h), 0.0f);
    if (charts && charts->empty()) charts = nullptr;
    const bool usable = !field.empty() && field.channels >= 3 &&
                        (!charts || (charts->width == w && charts->height == h));
    if (usable) {
        std::map<int, Box> boxes;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const int id = charts ? charts->at(x, y) : 0;
                if (id < 0) continue;
                Box& b = boxes[id];
                b.x0 = std::min(b.x0, x), b.y0 = std::min(b.y0, y);
                b.x1 = std::max(b.x1, x), b.y1 = std::max(b.y1, y);
            }
        const std::vector<float> k = gaussianKernel(sigma, std::max(w, h));
        for (const auto& [id, box] : boxes)
            blurChart(field, charts, id, box, k, out, cov);
    }
    if (coverage) *coverage = std::move(cov);
    return out;
}

} // namespace dermis
