#include "sampling.h"

namespace dermis {

Vec2 sampleConcentricDisk(Vec2 u) {
    const Vec2 o = 2.0f * u - Vec2(1.0f);
    if (o.x == 0 && o.y == 0) return Vec2(0);
    float r, theta;
    if (std::abs(o.x) > std::abs(o.y)) {
        r = o.x;
        theta = (kPi / 4) * (o.y / o.x);
    } else {
        r = o.y;
        theta = kPi / 2 - (kPi / 4) * (o.x / o.y);
    }
    return r * Vec2(std::cos(theta), std::sin(theta));
}

Vec3 sampleCosineHemisphere(Vec2 u) {
    const Vec2 d = sampleConcentricDisk(u);
    const float z = safeSqrt(1 - d.x * d.x - d.y * d.y);
    return Vec3(d.x, d.y, z);
}

Vec3 sampleUniformSphere(Vec2 u) {
    const float z = 1 - 2 * u.x;
    const float r = safeSqrt(1 - z * z);
    const float phi = kTwoPi * u.y;
    return Vec3(r * std::cos(phi), r * std::sin(phi), z);
}

Vec3 sampleUniformCone(Vec2 u, float cosMax) {
    const float cosTheta = (1 - u.x) + u.x * cosMax;
    const float sinTheta = safeSqrt(1 - cosTheta * cosTheta);
    const float phi = u.y * kTwoPi;
    return Vec3(std::cos(phi) * sinTheta, std::sin(phi) * sinTheta, cosTheta);
}

Distribution1D::Distribution1D(const std::vector<float>& weights) : func_(weights) {
    const int n = int(func_.size());
    for (float& f : func_)
        if (!(f >= 0) || !std::isfinite(f)) f = 0; // NaN, Inf or negative weights carry no mass
    cdf_.assign(n + 1, 0.0f);
    double acc = 0;
    for (int i = 0; i < n; ++i) {
        acc += double(func_[i]) / n;
        cdf_[i + 1] = float(acc);
    }
    integral_ = float(acc);
    if (integral_ <= 0) {
        // Degenerate: fall back to uniform so sampling stays defined.
        for (int i = 0; i < n; ++i) {
            func_[i] = 1;
            cdf_[i + 1] = float(i + 1) / n;
        }
        integral_ = 1;
    } else {
        for (int i = 1; i <= n; ++i)
            cdf_[i] /= integral_;
    }
    cdf_[n] = 1;
}

float Distribution1D::sample(float u, float* pdfOut, int* binOut) const {
    const int n = size();
    int lo = 0, hi = n; // find last cdf_[i] <= u
    while (hi - lo > 1) {
        const int mid = (lo + hi) / 2;
        if (cdf_[mid] <= u)
            lo = mid;
        else
            hi = mid;
    }
    const int i = std::min(lo, n - 1);
    float du = u - cdf_[i];
    const float width = cdf_[i + 1] - cdf_[i];
    if (width > 0) du /= width;
    if (pdfOut) *pdfOut = func_[i] / integral_;
    if (binOut) *binOut = i;
    return std::min((i + du) / n, 0x1.fffffep-1f);
}

float Distribution1D::pdf(float x) const {
    const int n = size();
    if (n == 0) return 0;
    const int i = std::clamp(int(x * n), 0, n - 1);
    return func_[i] / integral_;
}

Distribution2D::Distribution2D(const std::vector<float>& weights, int width, int height) {
    conditional_.reserve(height);
    std::vector<float> marginal(height);
    for (int v = 0; v < height; ++v) {
        std::vector<float> row(weights.begin() + size_t(v) * width,
                               weights.begin() + size_t(v + 1) * width);
        conditional_.emplace_back(row);
        double sum = 0;
        for (float w : row)
            if (w > 0 && std::isfinite(w)) sum += w;
        marginal[v] = float(sum / width);
    }
    marginal_ = Distribution1D(marginal);
}

Vec2 Distribution2D::sample(Vec2 u, float* pdfOut) const {
    float pdfs[2];
    int v;
    const float d1 = marginal_.sample(u.y, &pdfs[1], &v);
    const float d0 = conditional_[v].sample(u.x, &pdfs[0], nullptr);
    *pdfOut = pdfs[0] * pdfs[1];
    return Vec2(d0, d1);
}

float Distribution2D::pdf(Vec2 p) const {
    const int h = int(conditional_.size());
    const int v = std::clamp(int(p.y * h), 0, h - 1);
    return conditional_[v].pdf(p.x) * marginal_.pdf(p.y);
}

} // namespace dermis
