// The path tracer: next-event estimation with multiple importance sampling,
// Russian roulette, a maximum depth; progressive (passes of samples added to
// a Film), multi-threaded with TBB, and deterministic: a pixel's samples
// depend only on (seed, pixel, sample index), so the image is the same for a
// fixed seed whatever the thread count.
#pragma once

#include "camera.h"
#include "dipole_cache.h"
#include "film.h"
#include "world.h"

#include <atomic>
#include <cstdint>
#include <memory>

namespace dermis {

struct RenderSettings {
    int width = 512, height = 512;
    int samplesPerPixel = 16;
    int maxDepth = 8;
    uint64_t seed = 0;
    int threads = 0; // 0 = all cores
    ShadingOptions shading;
    DipoleSettings dipole; // the sss-dipole mode's irradiance pass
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
    // In the sss-dipole mode this runs the irradiance pass over the skin meshes first.
    Renderer(const World& world, const Camera& camera, const RenderSettings& settings);
    ~Renderer();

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
    // Direct irradiance E = integral of L cos over the hemisphere of n at a surface point
    // (lights and environment, shadowed): `rays` light samples and as many cosine-sampled
    // rays, combined with MIS.
    RGB directIrradiance(const SurfaceHit& at, const Vec3& n, class Rng& rng, int rays) const;
    // The sss-dipole irradiance pass, or null in the other modes.
    const DipoleCache* dipoleCache() const { return dipole_.get(); }

  private:
    int passSize() const;
    // Shading frame at a hit seen from wo (two-sided: normals turned to wo's side).
    ShadingContext shadingContext(const SurfaceHit& hit, const Vec3& wo, float coneWidth) const;
    // Light emitted towards ray.o along the ray by every emitter in front of the hit (at tHit;
    // the environment when nothing was hit), MIS-weighted against a BSDF sample of
    // solid-angle pdf `bsdfPdf` unless the ray comes from the camera.
    RGB emitted(const Ray& ray, bool hitSurface, float tHit, bool fromCamera, float bsdfPdf) const;
    void renderTile(int x0, int y0, int x1, int y1, int sampleBegin, int sampleEnd,
                    std::vector<RGB>& color, std::vector<RGB>& albedo,
                    PixelFirstHit* firstHits) const;

    const World& world_;
    Camera camera_;
    RenderSettings settings_;
    Film film_;
    std::unique_ptr<DipoleCache> dipole_;
    mutable RenderCounters counters_;
};

} // namespace dermis
