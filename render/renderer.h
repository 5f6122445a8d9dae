// The path tracer: next-event estimation with multiple importance sampling,
// Russian roulette, a maximum depth; progressive (passes of samples added to
// a Film), multi-threaded with TBB, and deterministic: a pixel's samples
// depend only on (seed, pixel, sample index), so the image is the same for a
// fixed seed whatever the thread count.
#pragma once

#include "camera.h"
#include "film.h"
#include "world.h"

#include <atomic>
#include <cstdint>

namespace dermis {

struct RenderSettings {
    int width = 512, height = 512;
    int samplesPerPixel = 16;
    int maxDepth = 8;
    uint64_t seed = 0;
    int threads = 0; // 0 = all cores
    ShadingOptions shading;
    bool cameraSeesLights = true;
};

struct RenderCounters {
    std::atomic<uint64_t> cameraRays{0}, bounceRays{0}, shadowRays{0}, mediumRays{0},
        droppedSamples{0};
    void reset() { cameraRays = bounceRays = shadowRays = mediumRays = droppedSamples = 0; }
};

// Checks settings, fixing absurd ones; returns "" or a message for each fix
// (callers decide whether that is fatal).
std::string validateSettings(RenderSettings& s);

class Renderer {
  public:
    Renderer(const World& world, const Camera& camera, const RenderSettings& settings);

    // Adds `samples` samples to every pixel. Returns false when cancelled
    // (then the pass's partial samples are discarded: the film stays whole).
    bool renderPass(int samples, const std::atomic<bool>* cancel = nullptr);
    // Renders until settings.samplesPerPixel, calling progress(done, total) between passes.
    template <class Progress>
    bool renderAll(Progress&& progress, const std::atomic<bool>* cancel = nullptr) {
        while (film_.samplesPerPixel() < settings_.samplesPerPixel) {
            const int n = std::min(passSize(), settings_.samplesPerPixel - film_.samplesPerPixel());
            if (!renderPass(n, cancel)) return false;
            progress(film_.samplesPerPixel(), settings_.samplesPerPixel);
        }
        return true;
    }
    const Film& film() const { return film_; }
    Film& film() { return film_; }
    const RenderSettings& settings() const { return settings_; }
    const RenderCounters& counters() const { return counters_; }
    void reset() { film_.clear(); }

    // One path's radiance for a camera ray (exposed for tests).
    RGB radiance(const Ray& ray, class Rng& rng, PixelFirstHit* first, RGB* albedo) const;

  private:
    int passSize() const;
    void renderTile(int x0, int y0, int x1, int y1, int sampleBegin, int sampleEnd,
                    std::vector<RGB>& color, std::vector<RGB>& albedo,
                    PixelFirstHit* firstHits) const;

    const World& world_;
    Camera camera_;
    RenderSettings settings_;
    Film film_;
    mutable RenderCounters counters_;
};

} // namespace dermis
