// Accumulation buffers for every AOV. Beauty and albedo are averaged over
// samples; depth, normal and the ids come from each pixel's first sample,
// taken through the pixel centre, so they are exact and noise-free.
#pragma once

#include "core/image.h"
#include "core/math.h"

#include <string>
#include <vector>

namespace dermis {

// Uv: the texture coordinates at the first hit (the uv set its material reads; 0 where the mesh
// has none), which Hydra hosts ask for as the "primvars:st" AOV.
enum class Aov { Color, Albedo, Normal, Depth, PrimId, InstanceId, ElementId, Uv };
bool parseAov(const std::string& s, Aov* out);
const char* aovName(Aov a);
std::string aovNameList(); // "color, albedo, ... or elementId"
constexpr int kAovCount = 8;
// Channels of an AOV as the film resolves it: colour, albedo and normal 3, uv 2, the others 1.
inline int aovChannelCount(Aov a) {
    return a == Aov::Color || a == Aov::Albedo || a == Aov::Normal ? 3 : a == Aov::Uv ? 2 : 1;
}

// Pixels [x0, x1) x [y0, y1) of an image (x right, y down from the top row).
struct PixelWindow {
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    int width() const { return x1 - x0; }
    int height() const { return y1 - y0; }
    bool empty() const { return x1 <= x0 || y1 <= y0; }
    bool operator==(const PixelWindow& o) const {
        return x0 == o.x0 && y0 == o.y0 && x1 == o.x1 && y1 == o.y1;
    }
};

// Tile `index` (0-based) of a width x height image cut into `count` tiles: a grid of
// c columns by count / c rows, c the largest divisor of count at most its square root (16 is
// 4 x 4, 8 is 2 columns by 4 rows, a prime is rows). The tiles cover the image exactly once.
// Empty when index or count is out of range, or when the image has fewer rows or columns
// than the grid.
PixelWindow tileWindow(int index, int count, int width, int height);

struct PixelFirstHit {
    float depth = kInfinity; // eye-space distance along the view axis; inf = nothing hit
    Vec3 normal{0};
    Vec2 uv{0};
    int32_t primId = -1, instanceId = -1, elementId = -1;
};

// Where a pixel's first hit is in the World (instance -1: nothing hit), for the AOVs that the
// World resolves (primvarAov). A film keeps these only when asked (RenderSettings::
// keepHitLocations): 16 bytes a pixel that most renders never read.
struct PixelHitLocation {
    int32_t instance = -1;
    uint32_t triangle = 0;
    float b1 = 0, b2 = 0;
};

// What the integrator records of a pixel's first hit.
struct FirstHit {
    PixelFirstHit aovs;
    PixelHitLocation location;
};

class Film {
  public:
    Film() = default;
    Film(int width, int height, bool keepHitLocations = false)
        : keepHitLocations_(keepHitLocations) {
        resize(width, height);
    }
    void resize(int width, int height);
    // Whether the film keeps its pixels' hit locations (from the next resize or clear on).
    void setKeepHitLocations(bool keep) { keepHitLocations_ = keep; }
    bool keepsHitLocations() const { return keepHitLocations_; }
    // Where the film's first pixel lies in the image (a cropped render's film covers only its
    // window); pixel (x, y) of the film is pixel (originX + x, originY + y) of the image.
    void setOrigin(int x, int y) {
        originX_ = x;
        originY_ = y;
    }
    int originX() const { return originX_; }
    int originY() const { return originY_; }
    // How many image pixels a film pixel stands for across and down: 1, or a preview's block
    // (Renderer::renderPreview), whose film pixel (x, y) shows image pixels
    // [originX + x * block, + block) x [originY + y * block, + block).
    void setBlock(int block) { block_ = std::max(block, 1); }
    int block() const { return block_; }
    void clear();
    int width() const { return width_; }
    int height() const { return height_; }
    size_t pixelCount() const { return size_t(width_) * size_t(height_); }

    // Written by the renderer: each pixel by one thread at a time.
    RGB* colorSum() { return color_.data(); }
    RGB* albedoSum() { return albedo_.data(); }
    PixelFirstHit* firstHits() { return first_.data(); }
    const PixelFirstHit* firstHits() const { return first_.data(); }
    // Null unless the film keeps them.
    PixelHitLocation* hitLocations() { return locations_.empty() ? nullptr : locations_.data(); }
    const PixelHitLocation* hitLocations() const {
        return locations_.empty() ? nullptr : locations_.data();
    }
    int samplesPerPixel() const { return samples_; }
    void setSamplesPerPixel(int s) { samples_ = s; }

    // The AOV as an image (colour 3 channels, normal 3, others 1).
    Image resolve(Aov aov) const;

  private:
    int width_ = 0, height_ = 0, samples_ = 0, originX_ = 0, originY_ = 0, block_ = 1;
    bool keepHitLocations_ = false;
    std::vector<RGB> color_, albedo_;
    std::vector<PixelFirstHit> first_;
    std::vector<PixelHitLocation> locations_;
};

} // namespace dermis
