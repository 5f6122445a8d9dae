// Warps from the unit square and tabulated distributions for importance sampling.
#pragma once

#include "math.h"

#include <vector>

namespace dermis {

Vec2 sampleConcentricDisk(Vec2 u);
// Cosine-weighted direction about +z; pdf = cos(theta) / pi.
Vec3 sampleCosineHemisphere(Vec2 u);
inline float cosineHemispherePdf(float cosTheta) {
    return cosTheta > 0 ? cosTheta * kInvPi : 0;
}
Vec3 sampleUniformSphere(Vec2 u);
inline float uniformSpherePdf() {
    return 1.0f / (4.0f * kPi);
}
// Uniform direction in the cone about +z with cos(half-angle) = cosMax.
Vec3 sampleUniformCone(Vec2 u, float cosMax);
inline float uniformConePdf(float cosMax) {
    return 1.0f / (kTwoPi * (1.0f - cosMax));
}

inline float powerHeuristic(float pdfA, float pdfB) {
    const float a = pdfA * pdfA, b = pdfB * pdfB;
    if (std::isinf(a)) return 1.0f;
    return (a + b) > 0 ? a / (a + b) : 0.0f;
}

// Piecewise-constant 1D distribution over [0, 1).
class Distribution1D {
  public:
    Distribution1D() = default;
    explicit Distribution1D(const std::vector<float>& weights);
    // Returns a continuous sample in [0,1), its pdf (w.r.t. [0,1)) and the bin.
    float sample(float u, float* pdf, int* bin) const;
    float pdf(float x) const;
    float integral() const { return integral_; }
    int size() const { return int(func_.size()); }
    float binProbability(int i) const { return size() ? func_[i] / (integral_ * size()) : 0; }

  private:
    std::vector<float> func_, cdf_;
    float integral_ = 0;
};

// Piecewise-constant 2D distribution over [0,1)^2 (rows = v).
class Distribution2D {
  public:
    Distribution2D() = default;
    Distribution2D(const std::vector<float>& weights, int width, int height);
    Vec2 sample(Vec2 u, float* pdf) const;
    float pdf(Vec2 p) const;
    bool valid() const { return !conditional_.empty(); }

  private:
    std::vector<Distribution1D> conditional_;
    Distribution1D marginal_;
};

} // namespace dermis
