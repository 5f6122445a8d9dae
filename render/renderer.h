// Progressive rendering into a Film: passes of samples, multi-threaded with TBB, and
// deterministic: a pixel's samples depend only on (seed, pixel, sample index), so the image
// is the same for a fixed seed whatever the thread count. The light transport is the
// PathTracer's (integrator.h), with one SubsurfaceMethod per subsurface mode that some
// material of the scene renders in.
#pragma once

#include "camera.h"
#include "dipole_cache.h"
#include "film.h"
#include "hybrid_method.h"
#include "integrator.h"
#include "world.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>

namespace dermis {

struct RenderSettings {
    int width = 512, height = 512;
    int samplesPerPixel = 16;
    int maxDepth = 8;
    uint64_t seed = 0;
    int threads = 0; // 0 = all cores
    // The pixels to render; empty: the whole image. The film then covers only this window, and
    // its pixels are bit for bit those of a whole-image render (tiles of a frame merge exactly;
    // the set-up passes still look at the whole image).
    PixelWindow crop;
    // Whether the film keeps where each pixel's first hit is (primvarAov reads it).
    bool keepHitLocations = false;
    ShadingOptions shading;
    DipoleSettings dipole; // the sss-dipole mode's irradiance pass
    HybridSettings hybrid;
};

// Checks settings, fixing absurd ones; returns "" or a message for each fix
// (callers decide whether that is fatal).
std::string validateSettings(RenderSettings& s);

// The block size of a preview (Renderer::renderPreview) of about 128 pixels on its longer side
// (Cycles' viewport starts at 64): a power of two from 1 (no preview: the image is small) to 8.
int previewBlockSize(int width, int height);

// A primvar AOV (Hydra's "primvars:NAME" besides st): the value of the primvar of scene slot
// `slot` (MeshPrimvar::slot) at each pixel's first hit, in four channels; 0 where nothing is hit
// or the mesh has no such primvar, and everywhere when the film keeps no hit locations
// (RenderSettings::keepHitLocations).
Image primvarAov(const World& world, const Film& film, int slot);

class Renderer {
  public:
    // Runs the irradiance passes of the sss-dipole and hybrid methods first when a material
    // renders in them.
    Renderer(const World& world, const Camera& camera, const RenderSettings& settings);
    ~Renderer();
    Renderer(const Renderer&) = delete; // the tracer and methods refer to its members
    Renderer& operator=(const Renderer&) = delete;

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
    // A quick look before the first pass, for hosts that show progress: one path through the
    // centre of the first pixel of each `block` x `block` block of pixels (that pixel's first
    // sample, as the first pass traces it), in `out`: a film of a pixel per block
    // (Film::block()), so that the preview touches no more memory than it traces. The film is
    // not touched. Returns false when cancelled.
    bool renderPreview(int block, Film* out, const std::atomic<bool>* cancel = nullptr) const;
    // Sized to the crop window by the first pass (empty before it: allocating a film is a
    // large part of the first image's time, and a preview does not need it).
    const Film& film() const { return film_; }
    Film& film() { return film_; }
    const RenderSettings& settings() const { return settings_; }
    // Everything the finished passes counted (the dipole's irradiance pass included).
    const PathCounters& counters() const { return counters_; }
    void reset() { film_.clear(); }

    // Replays sample `sample` of pixel (x, y) exactly as a pass traces it, with a line per
    // path event in `log`; returns its radiance.
    RGB debugSample(int x, int y, int sample, std::string* log) const;
    const PathTracer& tracer() const { return *tracer_; }
    // The sss-dipole irradiance pass and the hybrid method (with its own), or null when no
    // material renders in the mode.
    const DipoleCache* dipoleCache() const;
    const HybridMethod* hybrid() const { return hybrid_; }
    // Seconds the constructor took (the irradiance passes and what the methods precompute),
    // and a line per method that did such work, saying what it built: "" when none did.
    double setupSeconds() const { return setupSeconds_; }
    std::string setupReport() const;

  private:
    // An irradiance cache over the instances whose material renders in `mode`.
    std::unique_ptr<DipoleCache> buildIrradianceCache(ShadingMode mode, ShadingMode passShadeAs,
                                                      const DipoleSettings& settings,
                                                      const ModeTable& modes);
    int passSize() const;
    // Samples [sampleBegin, sampleEnd) of every `stride`-th pixel of the crop window's rows and
    // columns (1: every pixel), in parallel, into `target`, a film of one pixel per `stride` x
    // `stride` block of the window: their sums in `color` and `albedo` and their first hits in
    // the target's first-hit records (by target pixel), what they counted added to `counters`.
    // False when cancelled.
    bool tracePixels(int stride, int sampleBegin, int sampleEnd, RGB* color, RGB* albedo,
                     Film* target, PathCounters* counters, const std::atomic<bool>* cancel) const;
    void renderTile(int x0, int y0, int x1, int y1, int stride, int sampleBegin, int sampleEnd,
                    RGB* color, RGB* albedo, Film* target, PathCounters& counters) const;
    RGB pixelSample(int x, int y, int sample, PathCounters& counters, FirstHit* first, RGB* albedo,
                    std::string* log) const;
    // A sample's camera ray, and its generator as the path goes on with it.
    Ray cameraSample(int x, int y, int sample, Rng* rng) const;

    const World& world_;
    Camera camera_;
    RenderSettings settings_;
    Film film_;
    std::vector<RGB> passColor_, passAlbedo_; // a pass's sums, kept from pass to pass
    std::vector<std::unique_ptr<SubsurfaceMethod>> methods_;
    const class DipoleMethod* dipole_ = nullptr;
    const HybridMethod* hybrid_ = nullptr;
    std::unique_ptr<PathTracer> tracer_;
    PathCounters counters_;
    double setupSeconds_ = 0;
};

} // namespace dermis
