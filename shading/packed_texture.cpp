#include "packed_texture.h"

namespace dermis {

PackedTexture::PackedTexture(Image base, TextureWrap wrapS, TextureWrap wrapT)
    : channels_(base.channels), wrapS_(wrapS), wrapT_(wrapT) {
    levels_.push_back({base.width, base.height, std::move(base.pixels)});
    while (levels_.back().width > 1 || levels_.back().height > 1) {
        const Level& src = levels_.back();
        Level dst{std::max(1, src.width / 2), std::max(1, src.height / 2), {}};
        dst.texels.assign(size_t(dst.width) * dst.height * channels_, 0.0f);
        for (int y = 0; y < dst.height; ++y)
            for (int x = 0; x < dst.width; ++x) {
                float* d = &dst.texels[(size_t(y) * dst.width + x) * channels_];
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx) {
                        const int sx = std::min(2 * x + dx, src.width - 1),
                                  sy = std::min(2 * y + dy, src.height - 1);
                        const float* s = &src.texels[(size_t(sy) * src.width + sx) * channels_];
                        for (int c = 0; c < channels_; ++c)
                            d[c] += 0.25f * s[c];
                    }
            }
        levels_.push_back(std::move(dst));
    }
}

size_t PackedTexture::bytes() const {
    size_t n = 0;
    for (const Level& l : levels_)
        n += l.texels.size() * sizeof(float);
    return n;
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

void PackedTexture::bilinear(const Level& l, Vec2 st, int first, int count, float* out) const {
    const float x = st.x * l.width - 0.5f, y = st.y * l.height - 0.5f;
    const float fx0 = std::floor(x), fy0 = std::floor(y);
    const float fx = x - fx0, fy = y - fy0;
    // Clamp before converting: st can be huge (tiling) or slightly out of range.
    const int x0 = int(std::clamp(fx0, -1e8f, 1e8f)), y0 = int(std::clamp(fy0, -1e8f, 1e8f));
    const float w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
    const int xs[2] = {wrapIndex(x0, l.width, wrapS_), wrapIndex(x0 + 1, l.width, wrapS_)};
    const int ys[2] = {wrapIndex(y0, l.height, wrapT_), wrapIndex(y0 + 1, l.height, wrapT_)};
    for (int c = 0; c < count; ++c)
        out[c] = 0;
    for (int k = 0; k < 4; ++k) {
        const int xi = xs[k & 1], yi = ys[k >> 1];
        if (xi < 0 || yi < 0) continue;
        const float* t = &l.texels[(size_t(yi) * l.width + xi) * channels_ + first];
        for (int c = 0; c < count; ++c)
            out[c] += w[k] * t[c];
    }
}

void PackedTexture::lookup(Vec2 st, float width, int first, int count, float* out) const {
    const float texels = std::max(0.0f, std::isfinite(width) ? width : 0.0f) *
                         float(std::max(levels_[0].width, levels_[0].height));
    const float level = texels > 1 ? std::min(std::log2(texels), float(levels_.size() - 1)) : 0.0f;
    const int l0 = int(level);
    const float f = level - l0;
    bilinear(levels_[l0], st, first, count, out);
    if (f > 0 && l0 + 1 < int(levels_.size())) {
        float hi[12];
        bilinear(levels_[l0 + 1], st, first, count, hi);
        for (int c = 0; c < count; ++c)
            out[c] = (1 - f) * out[c] + f * hi[c];
    }
}

} // namespace dermis
