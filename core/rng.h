// Deterministic random numbers. A sample's stream depends only on
// (seed, pixel, sample index), never on which thread draws it, so an image is
// the same for a fixed seed whatever the thread count.
#pragma once

#include <cstdint>

namespace dermis {

inline uint64_t mixBits(uint64_t v) {
    v ^= v >> 31;
    v *= 0x7fb5d329728ea185ULL;
    v ^= v >> 27;
    v *= 0x81dadef4bc2dd44dULL;
    v ^= v >> 33;
    return v;
}

inline uint64_t hashCombine(uint64_t a, uint64_t b) {
    return mixBits(a ^ (mixBits(b) + 0x9e3779b97f4a7c15ULL));
}

// PCG32 (O'Neill 2014).
class Rng {
  public:
    Rng() { seed(0, 0); }
    Rng(uint64_t seq, uint64_t offset) { seed(seq, offset); }
    void seed(uint64_t seq, uint64_t offset) {
        state_ = 0u;
        inc_ = (seq << 1u) | 1u;
        nextU32();
        state_ += offset;
        nextU32();
    }
    uint32_t nextU32() {
        const uint64_t old = state_;
        state_ = old * 0x5851f42d4c957f2dULL + inc_;
        const uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        const uint32_t rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((~rot + 1u) & 31));
    }
    // Uniform in [0, 1).
    float next() {
        const float v = float(nextU32() >> 8) * 0x1p-24f;
        return v;
    }

  private:
    uint64_t state_, inc_;
};

// The stream for one camera sample of one pixel.
inline Rng pixelSampleRng(uint64_t seed, uint32_t x, uint32_t y, uint32_t sampleIndex) {
    const uint64_t pixel = (uint64_t(y) << 32) | x;
    return Rng(hashCombine(seed, pixel), mixBits(sampleIndex + 1));
}

} // namespace dermis
