// An in-memory mipmapped texture of float channels with trilinear filtering,
// for the wavelength-dependent normal set (specular, red, green, blue normal
// maps of one material, packed 3 channels each). OpenImageIO's TextureSystem
// costs about 0.8 us per 3-channel look-up and scales with the channel count
// (3.3 us for 12 here); `dermis-bench texture` measures both; the set is read once
// through OIIO and looked up here, in every shading mode, so that the
// technique and its single-map baseline pay the same per channel.
#pragma once

#include "core/image.h"
#include "texture.h"

#include <vector>

namespace dermis {

class PackedTexture {
  public:
    // Builds the pyramid (2x2 box filter) from a base level.
    explicit PackedTexture(Image base, TextureWrap wrapS, TextureWrap wrapT);
    int channels() const { return channels_; }
    size_t bytes() const;
    // Channels [first, first + count) at st (texture space, t = 0 at the top row),
    // filter width in st units.
    void lookup(Vec2 st, float width, int first, int count, float* out) const;

  private:
    struct Level {
        int width, height;
        std::vector<float> texels;
    };
    void bilinear(const Level& l, Vec2 st, int first, int count, float* out) const;
    std::vector<Level> levels_;
    int channels_;
    TextureWrap wrapS_, wrapT_;
};

} // namespace dermis
