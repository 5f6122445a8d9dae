// A plain float image (interleaved channels) and its file I/O through OpenImageIO.
// Used by the film, the preprocessor and the tests; colour management lives in
// shading/color.h, not here.
#pragma once

#include "math.h"

#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace dermis {

struct Image {
    int width = 0;
    int height = 0;
    int channels = 0;
    std::vector<float> pixels; // row-major, top row first, interleaved

    Image() = default;
    Image(int w, int h, int c, float fill = 0.0f)
        : width(w), height(h), channels(c), pixels(size_t(w) * size_t(h) * size_t(c), fill) {}

    bool empty() const { return width <= 0 || height <= 0 || channels <= 0; }
    size_t index(int x, int y) const { return (size_t(y) * size_t(width) + size_t(x)) * channels; }
    float* at(int x, int y) { return &pixels[index(x, y)]; }
    const float* at(int x, int y) const { return &pixels[index(x, y)]; }
    Vec3 rgb(int x, int y) const {
        const float* p = at(x, y);
        return channels >= 3 ? Vec3(p[0], p[1], p[2]) : Vec3(p[0]);
    }
    void setRgb(int x, int y, const Vec3& v) {
        float* p = at(x, y);
        for (int c = 0; c < std::min(channels, 3); ++c)
            p[c] = v[c];
    }
};

struct ImageReadResult {
    bool ok = false;
    std::string error;      // one line naming the file and what is wrong
    int bitsPerChannel = 0; // of the file's pixel data (8, 16, 32...)
    bool isFloat = false;
    std::string fileColorSpace; // what the file says of itself ("sRGB", "linear", or "")
};

// Reads any format OIIO knows into float pixels, as stored (no colour conversion).
ImageReadResult readImage(const std::string& path, Image& out);

// What readImage checks before a library decodes anything, for the readers of image files that
// are not readImage (the texture system): the file exists, and its headers walked as their
// readers would walk them (PNG chunks; EXR attributes, channel lists, data windows), so that a
// hostile header is refused before a library misreads it. Returns "" or a one-line error
// naming the file.
std::string checkImageFile(const std::string& path);
// The sizes readImage accepts: positive, at most 2^30 pixels, and `floatCopies` float copies of
// the pixels within imageMemoryLimit(). Returns "" or a one-line error naming the file.
std::string checkImageSize(const std::string& path, int64_t width, int64_t height, int64_t channels,
                           double floatCopies);

// The most memory one decoded image may take (as float pixels): larger ones are
// refused with a message before anything is allocated. Default 4 GiB
// (16384 x 16384 RGBA), or DERMIS_MAX_IMAGE_MB from the environment.
void setImageMemoryLimit(size_t bytes);
size_t imageMemoryLimit();

// Runs `write` on a temporary file beside `path` (same extension, so format
// writers pick it up), then renames it over `path`; on failure nothing is left
// behind and `path` is untouched. `write` returns "" or a one-line error.
std::string writeFileAtomic(const std::string& path,
                            const std::function<std::string(const std::string& tmp)>& write);

// Writes atomically: to a temporary file beside `path`, then renamed over it.
// Extension picks the format; `bits` 8, 16 or 32 (float; EXR uses half for 16).
// Returns an empty string on success, else a one-line error.
std::string writeImageAtomic(const std::string& path, const Image& image, int bits = 32);

// Several images of one size as the channels of one EXR (32-bit float, zip), written as
// writeImageAtomic does: an AOV per layer, a render product's vars, a tile's AOVs. `names` has a
// name for each channel of each image, in order. The header can place the pixels at (x, y)
// inside a larger frame (fullWidth x fullHeight; 0: the image's own size) and carry attributes.
struct ExrHeader {
    int x = 0, y = 0, fullWidth = 0, fullHeight = 0;
    std::vector<std::pair<std::string, std::string>> strings;
    std::vector<std::pair<std::string, int>> ints;
};
std::string writeLayeredExr(const std::string& path, const std::vector<const Image*>& images,
                            const std::vector<std::string>& names, const ExrHeader& header = {});

} // namespace dermis
