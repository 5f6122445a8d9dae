// In-memory mipmapped textures for the wavelength-dependent normal set (specular, red, green,
// blue normal maps of one material), looked up with trilinear filtering in every shading mode,
// so that the technique and its single-map baseline pay the same per map. OpenImageIO's
// TextureSystem costs about 0.8 us per 3-channel look-up and scales with the channel count
// (3.3 us for 12); `dermis-bench texture` measures it beside these.
//
// CompactNormalSet is what renders use: each normal of each texel of each level is a unit
// vector in 32 bits (stereographic, below), a third of the 12 floats a texel of the float
// pyramid takes. PackedTexture is that float pyramid: the exact reference the
// compact set is measured against (tests, `dermis-bench texture`).
#pragma once

#include "core/image.h"
#include "texture.h"

#include <cstdint>
#include <vector>

namespace dermis {

// A 2x2 box-filtered level (odd sizes repeat the last row or column), as both pyramids build.
Image halfSize(const Image& level);

// Where a trilinear look-up of filter width `width` (st units) reads: level and the weight of
// the next coarser one.
struct MipChoice {
    int level = 0;
    float fraction = 0;
};
MipChoice chooseMipLevel(float width, int finestWidth, int finestHeight, int levelCount);

// The four texels of a bilinear look-up in one level: texel indices (-1: outside, black wrap)
// and weights.
struct BilinearTaps {
    int64_t texel[4];
    float weight[4];
};
BilinearTaps bilinearTaps(int width, int height, Vec2 st, TextureWrap wrapS, TextureWrap wrapT);

class PackedTexture {
  public:
    // Builds the pyramid (halfSize) from a base level of at most 12 channels.
    explicit PackedTexture(Image base, TextureWrap wrapS, TextureWrap wrapT);
    int channels() const { return levels_[0].channels; }
    const std::vector<Image>& levels() const { return levels_; }
    size_t bytes() const;
    // Channels [first, first + count) at st (texture space, t = 0 at the top row),
    // filter width in st units.
    void lookup(Vec2 st, float width, int first, int count, float* out) const;

  private:
    std::vector<Image> levels_;
    TextureWrap wrapS_, wrapT_;
};

// A direction in 32 bits: its stereographic projection from the opposite pole (a point of the
// unit disk, 16 and 15 bits) and the hemisphere (the top bit); the code of the four nearest whose
// decoded direction is closest, at most 0.004 degrees off. Chosen over the octahedral map
// (0.0025 degrees) for the look-up: a projected point decodes with one division, rationally,
// where an octahedral one needs the fold of the lower hemisphere, a square root and a division,
// about twice the operations (`dermis-bench texture`). A zero or non-finite vector encodes as
// kZeroNormalCode, which decodes to the zero vector (a map's "no normal here", left to the
// shading normal), so a texel of the float set that is zero stays zero.
constexpr uint32_t kZeroNormalCode = 0; // a point outside the disk: no direction encodes to it
uint32_t encodeNormal(Vec3 n);
Vec3 decodeNormal(uint32_t code); // unit length, or zero for kZeroNormalCode

class CompactNormalSet {
  public:
    // `normals` (1..4) normals per texel on a width x height base level.
    CompactNormalSet(int width, int height, int normals, TextureWrap wrapS, TextureWrap wrapT);
    // Normal `i` of every texel of every level, from the first three channels of a base level
    // of this set's size: the coarser levels are the box-filtered vectors, each then encoded
    // (as the float pyramid's, whose directions they keep). False on a size mismatch.
    bool setNormal(int i, const Image& base);
    int normals() const { return normals_; }
    size_t bytes() const;
    // Normals [first, first + count) at st, as PackedTexture::lookup: the trilinear blend of
    // the texels' unit normals (not unit itself: the caller normalises after its own decoding).
    void lookup(Vec2 st, float width, int first, int count, Vec3* out) const;

  private:
    struct Level {
        int width, height;
        std::vector<uint32_t> codes; // texel-major: normals_ codes per texel
    };

    std::vector<Level> levels_;
    int normals_;
    TextureWrap wrapS_, wrapT_;
};

} // namespace dermis
