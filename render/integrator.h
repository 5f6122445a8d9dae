// The path tracer: next-event estimation with multiple importance sampling, Russian roulette
// and a maximum depth. At a vertex whose material renders in a subsurface mode, that mode's
// SubsurfaceMethod (render/subsurface.h) says how light travels below the surface; the
// tracer knows no method by name. Stateless once built: every thread traces with the same
// PathTracer, counting into its own PathCounters.
#pragma once

#include "counters.h"
#include "film.h"
#include "subsurface.h"
#include "world.h"

#include <array>
#include <string>

namespace dermis {

struct RenderSettings;

// Which method serves each shading mode (null: a surface mode), and the mode a material in
// each mode is shaded as (the identity, except where a pass substitutes one: the dipole's
// irradiance pass sees dipole skin as a diffuse surface, its cache not being built yet).
struct ModeTable {
    std::array<const SubsurfaceMethod*, kShadingModeCount> method{};
    std::array<ShadingMode, kShadingModeCount> shadeAs{};
    ModeTable() {
        for (int i = 0; i < kShadingModeCount; ++i)
            shadeAs[i] = ShadingMode(i);
    }
};

class PathTracer {
  public:
    // `pixelSpreadAngle` and `cameraForward` come from the camera (ray cones for texture
    // footprints; the depth AOV). `settings` must outlive the tracer.
    PathTracer(const World& world, const RenderSettings& settings, const ModeTable& modes,
               float pixelSpreadAngle, const Vec3& cameraForward);

    // Radiance along a camera ray, with the pixel's first-hit AOVs and albedo estimate when
    // asked. `log`, when given, receives a line per path event (dermis render
    // --debug-sample).
    RGB cameraRadiance(const Ray& ray, Rng& rng, PathCounters& counters, FirstHit* first,
                       RGB* albedo, std::string* log = nullptr) const;
    // The same, with the ray's closest hit already found (World::intersectCoherent), and the
    // shadow ray of the first hit's light sample left to the caller, who traces a pixel's
    // together (World::occludedCoherent): where `firstShadow` is pending and its ray is not
    // occluded, its contribution belongs to the returned radiance. The single-ray
    // cameraRadiance adds it last too, so that both give the same sums to the bit.
    struct TracedHit {
        bool found = false;
        const SurfaceHit* hit = nullptr; // when found
    };
    struct DeferredShadow {
        Ray ray;
        RGB contribution{0}; // the light sample's, times the path's throughput
        uint64_t sourceTag = ~0ull;
        bool pending = false;
    };
    RGB cameraRadiance(const Ray& ray, const TracedHit& firstHit, Rng& rng, PathCounters& counters,
                       FirstHit* first, RGB* albedo, DeferredShadow* firstShadow) const;

    // Irradiance entering the medium at a surface point through its specular layer: the
    // integral of L(wi) cos(n, wi) T_in(wi) over the hemisphere of its outward shading normal
    // n (the authored normals' side), T_in = Bsdf::layerTransmittanceIn. `lightRays` light
    // samples and `cosineRays` cosine samples, combined with MIS (the power heuristic with
    // sample counts); with `indirect`, each cosine sample carries a whole path
    // (interreflection), else only what it sees emitted. `albedo`, when given, receives the
    // surface's diffuse albedo there.
    RGB layerIrradiance(const SurfaceHit& at, Rng& rng, int lightRays, int cosineRays,
                        bool indirect, PathCounters& counters, RGB* albedo = nullptr) const;

    // The mode a material renders in with this tracer.
    ShadingMode modeFor(const MaterialDesc& m) const;

  private:
    struct PathState {
        bool fromCamera = true; // a camera ray (or one continuing it through cut-outs)
        float prevBsdfPdf = 0;  // solid-angle pdf of the direction that made the ray
        int depth = 0;
        int transparentSteps = 0, culledSteps = 0;
        float coneWidth = 0, coneSpread = 0;
        uint64_t sourceTag = ~0ull;
        uint32_t receiverGroups = 0;      // light linking: the groups of the surface the ray left
        const TracedHit* given = nullptr; // the first ray's hit, when already traced
        DeferredShadow* deferShadow = nullptr; // where the next light sample's shadow ray goes
    };
    RGB trace(Ray ray, PathState st, RGB beta, Rng& rng, PathCounters& counters, FirstHit* first,
              RGB* albedo, std::string* log) const;
    // Light emitted towards ray.o along the ray by every emitter in front of the hit (at tHit;
    // the environment when nothing was hit), MIS-weighted against a BSDF sample of
    // solid-angle pdf `bsdfPdf` unless the ray comes from the camera; from the lights that
    // light the light-linking groups `receiverGroups` of the surface at ray.o.
    RGB emitted(const Ray& ray, bool hitSurface, float tHit, bool fromCamera, float bsdfPdf,
                uint32_t receiverGroups) const;
    // Next-event estimation from a point with a Bsdf: one light sample, shadowed, MIS-weighted
    // (zero for a light not linked to the point's placement; its shadow rays see only the
    // light's shadow group). With `defer`, the shadow ray is not traced: it and the unshadowed
    // contribution go there (pending), and the return is zero.
    RGB nextEvent(const Bsdf& bsdf, const SurfaceHit& at, uint64_t sourceTag, Rng& rng,
                  PathCounters& counters, DeferredShadow* defer = nullptr) const;

    const World& world_;
    const RenderSettings& settings_;
    ModeTable modes_;
    float pixelSpread_;
    Vec3 cameraForward_;
};

} // namespace dermis
