#include "packed_texture.h"

#include <algorithm>
#include <cmath>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace dermis {

Image halfSize(const Image& src) {
    Image dst(std::max(1, src.width / 2), std::max(1, src.height / 2), src.channels);
    const int nc = src.channels;
    for (int y = 0; y < dst.height; ++y)
        for (int x = 0; x < dst.width; ++x) {
            float* d = dst.at(x, y);
            for (int dy = 0; dy < 2; ++dy)
                for (int dx = 0; dx < 2; ++dx) {
                    const float* s = src.at(std::min(2 * x + dx, src.width - 1),
                                            std::min(2 * y + dy, src.height - 1));
                    for (int c = 0; c < nc; ++c)
                        d[c] += 0.25f * s[c];
                }
        }
    return dst;
}

MipChoice chooseMipLevel(float width, int finestWidth, int finestHeight, int levelCount) {
    const float texels = std::max(0.0f, std::isfinite(width) ? width : 0.0f) *
                         float(std::max(finestWidth, finestHeight));
    const float level = texels > 1 ? std::min(std::log2(texels), float(levelCount - 1)) : 0.0f;
    MipChoice m;
    m.level = int(level);
    m.fraction = m.level + 1 < levelCount ? level - float(m.level) : 0.0f;
    return m;
}

namespace {
// Maps an integer texel coordinate into [0, n) per the wrap mode; -1 = black.
int wrapIndex(int i, int n, TextureWrap w) {
    switch (w) {
    case TextureWrap::Clamp:
        return std::clamp(i, 0, n - 1);
    case TextureWrap::Black:
        return i < 0 || i >= n ? -1 : i;
    case TextureWrap::Mirror: {
        const int period = 2 * n;
        int m = i % period;
        if (m < 0) m += period;
        return m < n ? m : period - 1 - m;
    }
    default: {
        const int m = i % n;
        return m < 0 ? m + n : m;
    }
    }
}
} // namespace

BilinearTaps bilinearTaps(int width, int height, Vec2 st, TextureWrap wrapS, TextureWrap wrapT) {
    const float x = st.x * float(width) - 0.5f, y = st.y * float(height) - 0.5f;
    const float fx0 = std::floor(x), fy0 = std::floor(y);
    const float fx = x - fx0, fy = y - fy0;
    // Clamp before converting: st can be huge (tiling) or slightly out of range.
    const int x0 = int(std::clamp(fx0, -1e8f, 1e8f)), y0 = int(std::clamp(fy0, -1e8f, 1e8f));
    const int xs[2] = {wrapIndex(x0, width, wrapS), wrapIndex(x0 + 1, width, wrapS)};
    const int ys[2] = {wrapIndex(y0, height, wrapT), wrapIndex(y0 + 1, height, wrapT)};
    BilinearTaps t;
    const float w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
    for (int k = 0; k < 4; ++k) {
        const int xi = xs[k & 1], yi = ys[k >> 1];
        t.texel[k] = xi < 0 || yi < 0 ? -1 : int64_t(yi) * width + xi;
        t.weight[k] = w[k];
    }
    return t;
}

PackedTexture::PackedTexture(Image base, TextureWrap wrapS, TextureWrap wrapT)
    : wrapS_(wrapS), wrapT_(wrapT) {
    levels_.push_back(std::move(base));
    while (levels_.back().width > 1 || levels_.back().height > 1)
        levels_.push_back(halfSize(levels_.back()));
}

size_t PackedTexture::bytes() const {
    size_t n = 0;
    for (const Image& l : levels_)
        n += l.pixels.size() * sizeof(float);
    return n;
}

void PackedTexture::lookup(Vec2 st, float width, int first, int count, float* out) const {
    constexpr int kMaxChannels = 12;
    count = std::clamp(count, 0, std::min(kMaxChannels, channels() - first));
    const MipChoice m =
        chooseMipLevel(width, levels_[0].width, levels_[0].height, int(levels_.size()));
    auto bilinear = [&](const Image& l, float* v) {
        const BilinearTaps taps = bilinearTaps(l.width, l.height, st, wrapS_, wrapT_);
        for (int c = 0; c < count; ++c)
            v[c] = 0;
        for (int k = 0; k < 4; ++k) {
            if (taps.texel[k] < 0) continue;
            const float* t = &l.pixels[size_t(taps.texel[k]) * l.channels + first];
            for (int c = 0; c < count; ++c)
                v[c] += taps.weight[k] * t[c];
        }
    };
    bilinear(levels_[m.level], out);
    if (m.fraction > 0) {
        float hi[kMaxChannels];
        bilinear(levels_[m.level + 1], hi);
        for (int c = 0; c < count; ++c)
            out[c] = (1 - m.fraction) * out[c] + m.fraction * hi[c];
    }
}

namespace {
// The code's fields: a = (u - 2^15) / 2^15 in the low 16 bits, b = (v - 2^14) / 2^14 in the next
// 15, the lower hemisphere in the top bit. (a, b) is the stereographic projection of the
// direction from the pole opposite its hemisphere, inside the unit disk.
constexpr uint32_t kFieldA = 0xffffu, kFieldB = 0x7fffu, kLowerHemisphere = 0x80000000u;
constexpr double kHalfA = 32768.0, kHalfB = 16384.0;

// The direction of the projected point (a, b) of a hemisphere: (2a, 2b, +-(1 - q)) / (1 + q)
// with q = a^2 + b^2, unit length by construction.
glm::dvec3 unprojected(double a, double b, bool lower) {
    const double q = a * a + b * b, z = 1 - q;
    return glm::dvec3(2 * a, 2 * b, lower ? -z : z) / (1 + q);
}

glm::dvec3 decodedExactly(uint32_t code) {
    return unprojected((double(code & kFieldA) - kHalfA) / kHalfA,
                       (double((code >> 16) & kFieldB) - kHalfB) / kHalfB,
                       (code & kLowerHemisphere) != 0);
}

#if defined(__SSE2__)
struct Lanes3 {
    __m128 x, y, z;
};
inline Lanes3 operator+(const Lanes3& p, const Lanes3& q) {
    return {_mm_add_ps(p.x, q.x), _mm_add_ps(p.y, q.y), _mm_add_ps(p.z, q.z)};
}

// Four codes decoded at once (as decodedExactly, without branches), each lane's unit vector
// times its weight; kZeroNormalCode lanes give zero. Kept in units of 1/kHalfA: with
// A = a kHalfA, B = b kHalfA and K = kHalfA the direction is (2K A, 2K B, +-(K^2 - q)) /
// (K^2 + q), q = A^2 + B^2 (exact integers below 2^31), and the x and y lanes still want the
// factor 2K, which the caller applies once to their sums (kScaleXY).
constexpr float kScaleXY = float(2 * kHalfA);
inline Lanes3 weightedDecoded(__m128i code, __m128 weight) {
    const __m128i a =
        _mm_sub_epi32(_mm_and_si128(code, _mm_set1_epi32(kFieldA)), _mm_set1_epi32(int(kHalfA)));
    const __m128i b = _mm_slli_epi32(
        _mm_sub_epi32(_mm_and_si128(_mm_srli_epi32(code, 16), _mm_set1_epi32(kFieldB)),
                      _mm_set1_epi32(int(kHalfB))),
        1); // into a's units
    const __m128 sign =
        _mm_castsi128_ps(_mm_and_si128(code, _mm_set1_epi32(int(kLowerHemisphere))));
    const __m128 x = _mm_cvtepi32_ps(a), y = _mm_cvtepi32_ps(b);
    const __m128 kk = _mm_set1_ps(float(kHalfA * kHalfA));
    const __m128 q = _mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y));
    const __m128 z = _mm_xor_ps(_mm_sub_ps(kk, q), sign);
    const __m128 isZero = _mm_castsi128_ps(_mm_cmpeq_epi32(code, _mm_setzero_si128()));
    const __m128 w = _mm_andnot_ps(isZero, _mm_div_ps(weight, _mm_add_ps(kk, q)));
    return {_mm_mul_ps(w, x), _mm_mul_ps(w, y), _mm_mul_ps(w, z)};
}

inline float horizontalSum(__m128 v) {
    alignas(16) float f[4];
    _mm_store_ps(f, v);
    return (f[0] + f[1]) + (f[2] + f[3]);
}
#endif
} // namespace

uint32_t encodeNormal(Vec3 n) {
    if (!isFinite(n)) return kZeroNormalCode;
    const glm::dvec3 d(n);
    const double length = glm::length(d);
    if (!(length > 1e-30) || !std::isfinite(length)) return kZeroNormalCode;
    const glm::dvec3 unit = d / length;
    const bool lower = unit.z < 0;
    const double a = unit.x / (1 + std::abs(unit.z)), b = unit.y / (1 + std::abs(unit.z));
    const double u = std::clamp(a * kHalfA + kHalfA, 0.0, double(kFieldA)),
                 v = std::clamp(b * kHalfB + kHalfB, 0.0, double(kFieldB));
    // The nearest of the four codes around (u, v) on the sphere, not in the plane: rounding
    // alone is further off where the projection stretches. Distances in double: the cosines
    // of these angles (1 - 1e-9) are all 1 in float.
    uint32_t best = kZeroNormalCode;
    double bestDistance = 1e30;
    for (double cu : {std::floor(u), std::ceil(u)})
        for (double cv : {std::floor(v), std::ceil(v)}) {
            const uint32_t code =
                uint32_t(cu) | (uint32_t(cv) << 16) | (lower ? kLowerHemisphere : 0u);
            if (code == kZeroNormalCode) continue; // (a, b) = (-1, -1): never the nearest
            const glm::dvec3 e = decodedExactly(code) - unit;
            if (glm::dot(e, e) < bestDistance) {
                bestDistance = glm::dot(e, e);
                best = code;
            }
        }
    return best;
}

Vec3 decodeNormal(uint32_t code) {
    return code == kZeroNormalCode ? Vec3(0) : Vec3(decodedExactly(code));
}

CompactNormalSet::CompactNormalSet(int width, int height, int normals, TextureWrap wrapS,
                                   TextureWrap wrapT)
    : normals_(std::clamp(normals, 1, 4)), wrapS_(wrapS), wrapT_(wrapT) {
    int w = std::max(1, width), h = std::max(1, height);
    for (;;) {
        // A look-up loads four codes from a texel's first: a set of fewer normals has codes
        // past the last texel (none of four).
        levels_.push_back(
            {w, h,
             std::vector<uint32_t>(size_t(w) * h * normals_ + 4 - normals_, kZeroNormalCode)});
        if (w == 1 && h == 1) break;
        w = std::max(1, w / 2);
        h = std::max(1, h / 2);
    }
}

bool CompactNormalSet::setNormal(int i, const Image& base) {
    if (i < 0 || i >= normals_ || base.width != levels_[0].width ||
        base.height != levels_[0].height || base.channels < 3)
        return false;
    Image level(base.width, base.height, 3);
    for (int y = 0; y < base.height; ++y)
        for (int x = 0; x < base.width; ++x)
            level.setRgb(x, y, base.rgb(x, y));
    for (size_t l = 0;; ++l) {
        Level& dst = levels_[l];
        for (int64_t t = 0; t < int64_t(dst.width) * dst.height; ++t) {
            const float* p = &level.pixels[size_t(t) * 3];
            dst.codes[size_t(t) * normals_ + i] = encodeNormal(Vec3(p[0], p[1], p[2]));
        }
        if (l + 1 == levels_.size()) break;
        level = halfSize(level); // from the float vectors, as the float pyramid
    }
    return true;
}

size_t CompactNormalSet::bytes() const {
    size_t n = 0;
    for (const Level& l : levels_)
        n += l.codes.size() * sizeof(uint32_t);
    return n;
}

void CompactNormalSet::lookup(Vec2 st, float width, int first, int count, Vec3* out) const {
    count = std::clamp(count, 0, normals_ - first);
    const MipChoice m =
        chooseMipLevel(width, levels_[0].width, levels_[0].height, int(levels_.size()));
    // Every texel is fetched before any is decoded, so that the cache misses of both levels
    // overlap (decoding first would leave the second level's fetches waiting behind it).
    const uint32_t* texel[8];
    float weight[8];
    int taps = 0;
    auto fetch = [&](const Level& l, float scale) {
        const BilinearTaps t = bilinearTaps(l.width, l.height, st, wrapS_, wrapT_);
        for (int k = 0; k < 4; ++k)
            if (t.texel[k] >= 0 && t.weight[k] > 0) {
                texel[taps] = &l.codes[size_t(t.texel[k]) * normals_];
                weight[taps++] = scale * t.weight[k];
            }
    };
    fetch(levels_[m.level], 1 - m.fraction);
    if (m.fraction > 0) fetch(levels_[m.level + 1], m.fraction);
#if defined(__SSE2__)
    // Taps padded to a group of four (a level) or eight with codes that decode to nothing, so
    // that the sums below are fixed trees: short dependency chains, the same order every time.
    alignas(16) static const uint32_t kNoCodes[4] = {kZeroNormalCode, kZeroNormalCode,
                                                     kZeroNormalCode, kZeroNormalCode};
    const int groups = taps > 4 ? 2 : 1;
    for (int i = taps; i < 4 * groups; ++i) {
        texel[i] = kNoCodes;
        weight[i] = 0;
    }
    Lanes3 sum;
    if (count == 1) {
        // One normal (a single map: the normal-mapping baseline): a SIMD lane per tap. The
        // lanes are set from registers: a vector loaded from four scalars just stored would
        // wait for the stores.
        auto group = [&](int i) {
            return weightedDecoded(
                _mm_setr_epi32(int(texel[i][first]), int(texel[i + 1][first]),
                               int(texel[i + 2][first]), int(texel[i + 3][first])),
                _mm_setr_ps(weight[i], weight[i + 1], weight[i + 2], weight[i + 3]));
        };
        sum = groups == 2 ? group(0) + group(4) : group(0);
        out[0] = Vec3(kScaleXY * horizontalSum(sum.x), kScaleXY * horizontalSum(sum.y),
                      horizontalSum(sum.z));
        return;
    }
    // A SIMD lane per normal of the texel (its codes are adjacent: one load); lanes past the
    // set's normals decode a neighbour's codes and are not stored.
    auto tap = [&](int i) {
        return weightedDecoded(_mm_loadu_si128(reinterpret_cast<const __m128i*>(texel[i])),
                               _mm_set1_ps(weight[i]));
    };
    sum = (tap(0) + tap(1)) + (tap(2) + tap(3));
    if (groups == 2) sum = sum + ((tap(4) + tap(5)) + (tap(6) + tap(7)));
    alignas(16) float fx[4], fy[4], fz[4];
    _mm_store_ps(fx, sum.x);
    _mm_store_ps(fy, sum.y);
    _mm_store_ps(fz, sum.z);
    for (int c = 0; c < count; ++c)
        out[c] = Vec3(kScaleXY * fx[first + c], kScaleXY * fy[first + c], fz[first + c]);
#else
    for (int c = 0; c < count; ++c) {
        out[c] = Vec3(0);
        for (int i = 0; i < taps; ++i)
            out[c] += weight[i] * decodeNormal(texel[i][first + c]);
    }
#endif
}

} // namespace dermis
