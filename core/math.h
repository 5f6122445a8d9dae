// Core maths shared by the engine, the shading library and the preprocessor.
// Vectors are glm types; this header adds what rendering needs on top of them:
// safe normalisation, orthonormal frames, floating-point error bounds.
#pragma once

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

namespace dermis {

using Vec2 = glm::vec2;
using Vec3 = glm::vec3;
using Vec4 = glm::vec4;
using Mat3 = glm::mat3;
using Mat4 = glm::mat4;
using RGB = glm::vec3; // linear scene-referred Rec.709 radiance or reflectance

constexpr float kPi = 3.14159265358979323846f;
constexpr float kInvPi = 0.31830988618379067154f;
constexpr float kTwoPi = 6.28318530717958647692f;
constexpr float kInfinity = std::numeric_limits<float>::infinity();
constexpr float kMachineEpsilon = std::numeric_limits<float>::epsilon() * 0.5f;

// gamma(n) bounds the relative error of n floating-point operations (pbrt 3.9).
constexpr float gammaBound(int n) {
    return (n * kMachineEpsilon) / (1 - n * kMachineEpsilon);
}

inline bool isFinite(float v) {
    return std::isfinite(v);
}
inline bool isFinite(const Vec3& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
inline bool isFinite(const Vec2& v) {
    return std::isfinite(v.x) && std::isfinite(v.y);
}
inline bool isFinite(const Vec4& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z) && std::isfinite(v.w);
}

inline float maxComponent(const Vec3& v) {
    return std::max(v.x, std::max(v.y, v.z));
}
inline float luminance(const RGB& c) {
    return 0.2126f * c.x + 0.7152f * c.y + 0.0722f * c.z;
}
inline float clamp01(float v) {
    return std::min(1.0f, std::max(0.0f, v));
}
inline float sqr(float v) {
    return v * v;
}
inline float safeSqrt(float v) {
    return std::sqrt(std::max(0.0f, v));
}
inline float safeAcos(float v) {
    return std::acos(std::clamp(v, -1.0f, 1.0f));
}

// Angle in degrees between two vectors; atan2 keeps small angles accurate,
// where acos of a float dot product cannot resolve below ~0.02 degrees.
inline double angleDeg(const Vec3& a, const Vec3& b) {
    const glm::dvec3 da(a), db(b);
    return std::atan2(glm::length(glm::cross(da, db)), glm::dot(da, db)) * 180.0 / M_PI;
}

// Normalises v, or returns the fallback when v has no usable length (zero, NaN, Inf).
inline Vec3 safeNormalize(const Vec3& v, const Vec3& fallback) {
    const float len2 = glm::dot(v, v);
    if (!(len2 > 1e-30f) || !std::isfinite(len2)) return fallback;
    return v / std::sqrt(len2);
}

// Unpolarised Fresnel reflectance of a smooth boundary for light arriving at
// cosine cosI (to the normal, either side) from a medium of index etaI into
// one of index etaT; 1 beyond the critical angle.
inline float fresnelDielectric(float cosI, float etaI, float etaT) {
    cosI = std::clamp(std::abs(cosI), 0.0f, 1.0f);
    if (!(etaI > 0) || !(etaT > 0)) return 0;
    const float sinT = etaI / etaT * std::sqrt(std::max(0.0f, 1 - cosI * cosI));
    if (sinT >= 1) return 1;
    const float cosT = std::sqrt(std::max(0.0f, 1 - sinT * sinT));
    const float rs = (etaI * cosI - etaT * cosT) / (etaI * cosI + etaT * cosT);
    const float rp = (etaT * cosI - etaI * cosT) / (etaT * cosI + etaI * cosT);
    return std::clamp(0.5f * (rs * rs + rp * rp), 0.0f, 1.0f);
}

// Right-handed orthonormal basis around a unit normal (Duff et al. 2017).
struct Frame {
    Vec3 t, b, n;
    Frame() : t(1, 0, 0), b(0, 1, 0), n(0, 0, 1) {}
    explicit Frame(const Vec3& normal) : n(normal) {
        const float sign = std::copysign(1.0f, n.z);
        const float a = -1.0f / (sign + n.z);
        const float bb = n.x * n.y * a;
        t = Vec3(1.0f + sign * n.x * n.x * a, sign * bb, -sign * n.x);
        b = Vec3(bb, sign + n.y * n.y * a, -n.y);
    }
    Frame(const Vec3& tangent, const Vec3& bitangent, const Vec3& normal)
        : t(tangent), b(bitangent), n(normal) {}
    Vec3 toLocal(const Vec3& v) const {
        return Vec3(glm::dot(v, t), glm::dot(v, b), glm::dot(v, n));
    }
    Vec3 toWorld(const Vec3& v) const { return t * v.x + b * v.y + n * v.z; }
};

inline uint32_t floatToBits(float f) {
    uint32_t u;
    std::memcpy(&u, &f, sizeof(u));
    return u;
}
inline float bitsToFloat(uint32_t u) {
    float f;
    std::memcpy(&f, &u, sizeof(f));
    return f;
}
inline float nextFloatUp(float v) {
    if (std::isinf(v) && v > 0.f) return v;
    if (v == -0.f) v = 0.f;
    uint32_t ui = floatToBits(v);
    ui = (v >= 0) ? ui + 1 : ui - 1;
    return bitsToFloat(ui);
}
inline float nextFloatDown(float v) {
    if (std::isinf(v) && v < 0.f) return v;
    if (v == 0.f) v = -0.f;
    uint32_t ui = floatToBits(v);
    ui = (v > 0) ? ui - 1 : ui + 1;
    return bitsToFloat(ui);
}

// Moves a ray origin off a surface by its floating-point error bound along the
// geometric normal, then one ulp further, so the spawned ray cannot re-hit the
// surface it left (pbrt-v3 3.9.5). `dir` picks the side.
inline Vec3 offsetRayOrigin(const Vec3& p, const Vec3& pError, const Vec3& ng, const Vec3& dir) {
    // A zero bound (a point with exactly representable coordinates on an
    // axis-aligned face) still needs the one-ulp nudge below to leave the plane.
    const float d = std::max(glm::dot(glm::abs(ng), pError), 1e-30f);
    Vec3 offset = d * ng;
    if (glm::dot(dir, ng) < 0) offset = -offset;
    Vec3 po = p + offset;
    for (int i = 0; i < 3; ++i) {
        if (offset[i] > 0)
            po[i] = nextFloatUp(po[i]);
        else if (offset[i] < 0)
            po[i] = nextFloatDown(po[i]);
    }
    return po;
}

// Transforms a point and bounds the rounding error of doing so (pbrt-v3 2.8).
inline Vec3 transformPointWithError(const Mat4& m, const Vec3& p, const Vec3& pErrorIn,
                                    Vec3* pErrorOut) {
    const Vec3 r = Vec3(m * Vec4(p, 1.0f));
    const Mat3 a = Mat3(m);
    Vec3 absSum(0.0f), errSum(0.0f);
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
            absSum[i] += std::abs(a[j][i] * p[j]);
            errSum[i] += std::abs(a[j][i]) * pErrorIn[j];
        }
        absSum[i] += std::abs(m[3][i]);
    }
    *pErrorOut = (gammaBound(3) + 1.0f) * errSum + gammaBound(3) * absSum;
    return r;
}

inline bool isFinite(const Mat4& m) {
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            if (!std::isfinite(m[c][r])) return false;
    return true;
}

// An affine transform has last row (0,0,0,1); projective ones make rays meaningless.
inline bool isAffine(const Mat4& m) {
    return m[0][3] == 0.0f && m[1][3] == 0.0f && m[2][3] == 0.0f && m[3][3] == 1.0f;
}

} // namespace dermis

#ifdef DERMIS_DEBUG_CHECKS
#include <cstdio>
#include <cstdlib>
#define DERMIS_DCHECK(cond)                                                                        \
    do {                                                                                           \
        if (!(cond)) {                                                                             \
            std::fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond);          \
            std::abort();                                                                          \
        }                                                                                          \
    } while (0)
#else
#define DERMIS_DCHECK(cond) ((void)0)
#endif
