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
constexpr float kOctScale = 65535.0f;

Vec3 decodeOctahedralPair(float u, float v) {
    float x = u * (2.0f / kOctScale) - 1.0f, y = v * (2.0f / kOctScale) - 1.0f;
    const float z = 1.0f - std::abs(x) - std::abs(y);
    const float fold = std::max(-z, 0.0f); // the lower hemisphere is folded over the diagonals
    x -= std::copysign(fold, x);           // as CompactNormalSet::bilinear
    y -= std::copysign(fold, y);
    const float inv = 1.0f / std::sqrt(x * x + y * y + z * z); // |(x, y, z)| >= 1/sqrt(3)
    return Vec3(x * inv, y * inv, z * inv);
}
#if defined(__SSE2__)
// Four octahedral codes decoded at once (as decodeOctahedralPair, without branches), each
// lane's unit vector times its weight added to (x, y, z); kZeroNormalCode lanes add nothing.
inline void addDecoded(__m128i code, __m128 weight, __m128* sx, __m128* sy, __m128* sz) {
    const __m128 toUnit = _mm_set1_ps(2.0f / kOctScale), one = _mm_set1_ps(1.0f);
    const __m128 signBit = _mm_set1_ps(-0.0f), zero = _mm_setzero_ps();
    const __m128i low16 = _mm_set1_epi32(0xffff);
    __m128 x = _mm_sub_ps(_mm_mul_ps(_mm_cvtepi32_ps(_mm_and_si128(code, low16)), toUnit), one);
    __m128 y = _mm_sub_ps(_mm_mul_ps(_mm_cvtepi32_ps(_mm_srli_epi32(code, 16)), toUnit), one);
    const __m128 z =
        _mm_sub_ps(_mm_sub_ps(one, _mm_andnot_ps(signBit, x)), _mm_andnot_ps(signBit, y));
    const __m128 fold = _mm_max_ps(_mm_sub_ps(zero, z), zero);
    // x and y are never 0 (65535 is odd): the fold goes against their sign.
    x = _mm_sub_ps(x, _mm_or_ps(fold, _mm_and_ps(signBit, x)));
    y = _mm_sub_ps(y, _mm_or_ps(fold, _mm_and_ps(signBit, y)));
    const __m128 len =
        _mm_sqrt_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)), _mm_mul_ps(z, z)));
    const __m128 isZero = _mm_castsi128_ps(_mm_cmpeq_epi32(code, _mm_setzero_si128()));
    const __m128 w = _mm_andnot_ps(isZero, _mm_div_ps(weight, len));
    *sx = _mm_add_ps(*sx, _mm_mul_ps(w, x));
    *sy = _mm_add_ps(*sy, _mm_mul_ps(w, y));
    *sz = _mm_add_ps(*sz, _mm_mul_ps(w, z));
}

inline float horizontalSum(__m128 v) {
    alignas(16) float f[4];
    _mm_store_ps(f, v);
    return (f[0] + f[1]) + (f[2] + f[3]);
}
#endif
} // namespace

uint32_t encodeOctahedral(Vec3 n) {
    const float l1 = std::abs(n.x) + std::abs(n.y) + std::abs(n.z);
    if (!isFinite(n) || !(l1 > 1e-30f) || !std::isfinite(l1)) return kZeroNormalCode;
    float x = n.x / l1, y = n.y / l1;
    if (n.z < 0) {
        const float fx = (1 - std::abs(y)) * (x >= 0 ? 1.0f : -1.0f);
        y = (1 - std::abs(x)) * (y >= 0 ? 1.0f : -1.0f);
        x = fx;
    }
    const float u = std::clamp((x * 0.5f + 0.5f) * kOctScale, 0.0f, kOctScale),
                v = std::clamp((y * 0.5f + 0.5f) * kOctScale, 0.0f, kOctScale);
    // The nearest of the four codes around (u, v) on the sphere, not in the plane: rounding
    // alone is up to twice as far off where the map stretches. Distances in double: the
    // cosines of these angles (1 - 1e-9) are all 1 in float.
    const glm::dvec3 unit = glm::normalize(glm::dvec3(n));
    uint32_t best = kZeroNormalCode;
    double bestDistance = 1e30;
    for (float cu : {std::floor(u), std::ceil(u)})
        for (float cv : {std::floor(v), std::ceil(v)}) {
            const uint32_t code = uint32_t(cu) | (uint32_t(cv) << 16);
            if (code == kZeroNormalCode) continue; // reserved; (1, 1) or (0, 1) is as near
            const glm::dvec3 d = glm::dvec3(decodeOctahedralPair(cu, cv)) - unit;
            if (glm::dot(d, d) < bestDistance) {
                bestDistance = glm::dot(d, d);
                best = code;
            }
        }
    return best;
}

Vec3 decodeOctahedral(uint32_t code) {
    if (code == kZeroNormalCode) return Vec3(0);
    return decodeOctahedralPair(float(code & 0xffffu), float(code >> 16));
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
            dst.codes[size_t(t) * normals_ + i] = encodeOctahedral(Vec3(p[0], p[1], p[2]));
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
    __m128 sx = _mm_setzero_ps(), sy = sx, sz = sx;
    if (count == 1) {
        // One normal (a single map: the normal-mapping baseline): a SIMD lane per tap, so two
        // decodes for a trilinear look-up where a lane per normal takes eight.
        for (int i0 = 0; i0 < taps; i0 += 4) {
            alignas(16) uint32_t code[4] = {kZeroNormalCode, kZeroNormalCode, kZeroNormalCode,
                                            kZeroNormalCode};
            alignas(16) float w[4] = {0, 0, 0, 0};
            for (int k = 0; k < 4 && i0 + k < taps; ++k) {
                code[k] = texel[i0 + k][first];
                w[k] = weight[i0 + k];
            }
            addDecoded(_mm_load_si128(reinterpret_cast<const __m128i*>(code)), _mm_load_ps(w), &sx,
                       &sy, &sz);
        }
        out[0] = Vec3(horizontalSum(sx), horizontalSum(sy), horizontalSum(sz));
        return;
    }
    // A SIMD lane per normal of the texel (its codes are adjacent: one load), without
    // branches; lanes past the set's normals decode a neighbour's codes and are not stored.
    __m128i codes[8];
    for (int i = 0; i < taps; ++i)
        codes[i] = _mm_loadu_si128(reinterpret_cast<const __m128i*>(texel[i]));
    for (int i = 0; i < taps; ++i)
        addDecoded(codes[i], _mm_set1_ps(weight[i]), &sx, &sy, &sz);
    alignas(16) float fx[4], fy[4], fz[4];
    _mm_store_ps(fx, sx);
    _mm_store_ps(fy, sy);
    _mm_store_ps(fz, sz);
    for (int c = 0; c < count; ++c)
        out[c] = Vec3(fx[first + c], fy[first + c], fz[first + c]);
#else
    for (int c = 0; c < count; ++c) {
        out[c] = Vec3(0);
        for (int i = 0; i < taps; ++i)
            out[c] += weight[i] * decodeOctahedral(texel[i][first + c]);
    }
#endif
}

} // namespace dermis
