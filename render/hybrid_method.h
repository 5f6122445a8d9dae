// The hybrid mode: the wavelength technique for light that leaves the skin near where it
// entered, and a coarse irradiance cache for the rest.
//
// The medium's radial exit profile says how much of its diffuse reflectance leaves within a
// near radius of the point of entry and how much further away: w, per channel. The profile
// is the engine's own random walk, tabulated (render/walk_profile.h; for the default skin at
// 2 mm, w is 0.40 in red, 0.16 in green, 0.05 in blue); a medium with a refracting boundary,
// which the table does not cover, takes the dipole's (render/dipole.h). The near part stays
// the surface's own diffuse layer, shaded with the per-channel normal maps, sharpened by what
// the far part of the profile had blurred into them (HybridMethod::adjustSurface); the far
// part is the irradiance the cache holds beyond that radius (IrradianceTree::farIrradiance, a
// mean weighted by the same profile), leaving as a Lambertian exit through the specular layer:
//   L = g ((1 - w) L_near + (1 - E(mu_o)) w albedo E_far / pi),
// g being the walk's reflectance over the albedo (within a few per cent of 1).
// E_far is a weighted mean, so under uniform light it is the local irradiance, and the mode
// gives the wavelength mode's image: it cannot reflect more than the wavelength mode does
// there. What it adds is light across shadow edges, curvature wider than the near radius and
// the far side of thin parts (ears, nostrils: within the radius, what faces the other way is
// far; the walls of a crease, facing the same side, are near).
//
// Cost: E_far is computed once per cache sample when the method is made (with the albedo
// there) and interpolated between samples at a path vertex (far_irradiance.h); w comes from
// a table per material over a channel's albedo, as does g. A vertex then costs a few hash-grid
// look-ups.
#pragma once

#include "dipole_cache.h"
#include "far_irradiance.h"
#include "subsurface.h"

#include <array>
#include <memory>

namespace dermis {

// The hybrid mode's settings: the near radius, and the irradiance cache, coarser than the
// dipole's (its samples need only resolve the far part of the profile).
struct HybridSettings {
    float nearRadiusMm = 2;
    DipoleSettings cache = coarseCache();
    // E_far is a mean over hundreds of samples (2 to 10 mm away in red): a few rays per sample
    // and a looser octree criterion than the dipole's are enough (the study's full face: with
    // 16 rays, 4 bounces and 0.1 sr the set-up took 4.8 s). Much looser is not: at 0.4 sr,
    // clusters across the near radius put E_far 12% off beside a shadow edge (test_dipole).
    static DipoleSettings coarseCache() {
        DipoleSettings s;
        s.sampleSpacingMm = 1;
        s.irradianceRays = 8;
        s.bounceRays = 2;
        s.maxSolidAngle = 0.2f;
        return s;
    }
};

class HybridMethod : public SubsurfaceMethod {
  public:
    // Precomputes the far irradiance at every sample of `cache` (in parallel).
    HybridMethod(const World& world, std::unique_ptr<DipoleCache> cache, float nearRadiusMm);
    ~HybridMethod() override;
    // Keeps 1 - w of the diffuse layer.
    void adjustSurface(const SurfaceHit& hit, const ShadingContext& ctx,
                       ShadedSurface& surf) const override;
    // The far part, w albedo E_far, as emitted light; the path goes on from the surface.
    SubsurfaceEvent scatter(const SubsurfaceVertex& v, Rng& rng,
                            PathCounters& counters) const override;
    const DipoleCache& cache() const { return *cache_; }

    // How a material with diffuse albedo `albedo` splits its light, per channel: the far
    // fraction w, and the gain by which the walk's reflectance exceeds the albedo. On an
    // instance the cache does not cover, w = 0 and gain 1: the wavelength mode there.
    struct Split {
        RGB w{0}, gain{1};
    };
    Split split(const SurfaceHit& hit, const RGB& albedo) const;
    // E_far at a surface point of a covered instance: interpolated between the samples, or
    // (where none reaches) from the octree.
    RGB farIrradiance(const SurfaceHit& hit, const Vec3& ng, const RGB& albedo) const;
    // Seconds spent on the far irradiance at the samples, and the memory it holds.
    double precomputeSeconds() const { return precomputeSeconds_; }
    size_t fieldBytes() const;

  private:
    // The split over a channel's albedo for one material (its medium's coefficients in a
    // channel depend on that channel's albedo alone: mediumFromMaterial), linear between 257
    // albedos.
    struct SplitTable {
        static constexpr int kSize = 256;
        std::array<std::array<float, kSize + 1>, 3> w, gain;
        Split at(const RGB& albedo) const;
    };
    float nearRadius(const MaterialDesc& mat) const;
    size_t tableSlot(int material) const;
    const SplitTable* table(int material) const;

    const World& world_;
    std::unique_ptr<DipoleCache> cache_;
    float nearRadiusMm_;
    std::vector<std::unique_ptr<SplitTable>> tables_;         // by material + 1; null: not built
    std::vector<std::unique_ptr<FarIrradianceField>> fields_; // by instance; null: no samples
    double precomputeSeconds_ = 0;
};

} // namespace dermis
