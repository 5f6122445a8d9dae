// Texture look-ups through OpenImageIO's TextureSystem: mipmapped, filtered,
// tiled EXR/TX used as they are. Files that are not scene-linear (sRGB 8-bit
// images, ACEScg...) are converted once, through OpenColorIO, into a mipmapped
// linear half-float EXR in a cache folder (as production renderers make .tx),
// so filtering happens in linear space.
#pragma once

#include "core/math.h"

#include <memory>
#include <string>
#include <vector>

namespace dermis {

enum class TextureWrap { Repeat, Clamp, Mirror, Black };

// How a texture is looked up: which file, its colour space, the UV transform
// (KHR_texture_transform / UsdTransform2d) and a scale/bias on the result
// (UsdUVTexture; glTF normal maps use scale 2, bias -1).
struct TextureRef {
    std::string path;
    // "auto": 8/16-bit integer files are sRGB, float files linear. Otherwise an
    // OCIO colour space name or alias ("sRGB", "raw", "linear", "ACEScg"...).
    std::string colorSpace = "auto";
    TextureWrap wrapS = TextureWrap::Repeat, wrapT = TextureWrap::Repeat;
    Vec2 uvScale{1, 1}, uvOffset{0, 0};
    float uvRotation = 0; // radians, counter-clockwise about the UV origin
    Vec4 scale{1, 1, 1, 1}, bias{0, 0, 0, 0};
    Vec4 fallback{0.5f, 0.5f, 0.5f, 1}; // used when the file cannot be read
    bool flipV = true;                  // glTF and USD put v = 0 at the image's bottom
};

struct Image;

using TextureHandle = int; // index into a TextureStore; -1 = none

class TextureStore {
  public:
    TextureStore();
    ~TextureStore();
    TextureStore(const TextureStore&) = delete;
    TextureStore& operator=(const TextureStore&) = delete;

    // Registers a texture and opens it. A missing or unreadable file is reported
    // once (naming it) and the handle then returns `ref.fallback`: rendering goes on.
    // The same reference to an unchanged file (time and size) returns the same handle, so a
    // store kept between World builds reads each file once.
    TextureHandle add(const TextureRef& ref);
    const TextureRef& ref(TextureHandle h) const;
    bool isValid(TextureHandle h) const; // file opened successfully
    int channels(TextureHandle h) const;
    int width(TextureHandle h) const; // of the finest level; 0 when not valid
    int height(TextureHandle h) const;

    // Filtered look-up at uv with a footprint `width` in uv units (0 = finest).
    // Non-finite texels come back replaced by the fallback. Thread-safe.
    Vec4 lookup(TextureHandle h, Vec2 uv, float width) const;

    // Up to four data maps with the same look-up coordinates (the wavelength-
    // dependent normal set) packed into one in-memory mipmapped texture: scale and
    // bias applied, each texel's vector kept as a direction in 32 bits (see
    // CompactNormalSet in packed_texture.h). Returns -1 when they cannot be packed
    // (colour data, different sizes or uv transforms, unreadable): then they are
    // looked up one by one.
    TextureHandle addPacked(const std::vector<TextureRef>& refs);
    // Maps [first, first + count) of a packed set at uv: the filtered blend of the texels'
    // unit vectors, to be normalised by the caller; false (use the fallbacks) on failure.
    bool lookupPacked(TextureHandle h, Vec2 uv, float width, int first, int count, Vec3* out) const;

    size_t size() const;

    // A store kept between World builds (a lookdev session re-exporting maps) would keep every
    // version of a file it ever read; a packed set holds a whole mip pyramid in memory. The
    // owner brackets each World build with these, at a time no World reads the store: what
    // the build did not add is released (its handle stays in range and gives the fallback).
    // Returns the number of entries released.
    void beginBuild();
    size_t endBuild();
    // Bytes of the in-memory packed sets (OpenImageIO's cache is bounded on its own).
    size_t residentBytes() const;
    size_t packedBytes(TextureHandle h) const; // of one packed set; 0 for any other handle

    // Folder for converted textures: $DERMIS_TEXTURE_CACHE, else
    // $XDG_CACHE_HOME/dermis/textures, else ~/.cache/dermis/textures.
    static std::string cacheDirectory();

  private:
    bool sampleRaw(TextureHandle h, Vec2 uv, float width, int nc, float* out) const;
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

Vec2 applyUvTransform(const TextureRef& ref, Vec2 uv);

// A data map of at least 3 channels (a normal map) as a packed set holds it: its first three
// channels with the reference's scale and bias applied, non-finite results replaced by the
// fallback. False when the file cannot be read or has fewer than 3 channels.
bool readDataMap(const TextureRef& ref, Image* out);

} // namespace dermis
