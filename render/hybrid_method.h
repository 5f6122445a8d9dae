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
// mean weighted by the same profile), leaving as a Lambertian exit through the specular layer.
// A thin part (an ear, a nostril's wing) adds the light that crossed it, E_T: the cache's
// samples on its far side weighted by the walk's slab transmittance (walk_profile.h), and
// keeps only the slab's share k of the reflectance, the rest having left by the far side:
//   L = g k ((1 - w) L_near + (1 - E(mu_o)) w albedo E_far / pi) + (1 - E(mu_o)) E_T / pi,
// g being the walk's reflectance over the albedo (within a few per cent of 1).
// E_far is a weighted mean, so under uniform light it is the local irradiance, and on a thick
// part the mode gives the wavelength mode's image: it cannot reflect more than the wavelength
// mode does there. On a flat slab under uniform light it gives the walk's slab reflectance
// plus its transmittance. What it adds is light across shadow edges, curvature wider than the
// near radius and light through thin parts (the walls of a crease, facing the same side, are
// near).
//
// Cost: E_far, E_T and k are computed once per cache sample when the method is made (with the
// albedo there) and interpolated between samples at a path vertex (far_irradiance.h); w comes
// from a table per material over a channel's albedo, as does g. A vertex then costs one
// look-up of the hash grid.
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
    // Samples 1 mm apart. In the study (relMSE of the close-up, the full face, the back-lit
    // ear) 1 mm gave 4.62e-3, 2.10e-3, 6.39e-3; 1.5 mm 4.46e-3, 2.17e-3, 4.83e-3 with a third of
    // the full face's set-up; 2 mm 4.12e-3, 2.26e-3, 5.63e-3. But at 1.5 mm a 1 mm slab's light
    // through it falls 6 to 14% short of the walk's (HybridMode.ThinPartTransmitsAsTheWalk):
    // the samples no longer resolve the transmission density, which peaks at the thickness.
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
    // Keeps k (1 - w) of the diffuse layer; returns the far part and the light through a thin
    // part (one look-up of the field for both).
    RGB adjustSurface(const SurfaceHit& hit, const ShadingContext& ctx,
                      ShadedSurface& surf) const override;
    // Nothing more: the path goes on from the surface.
    SubsurfaceEvent scatter(const SubsurfaceVertex&, Rng&, PathCounters&) const override {
        return {};
    }
    const DipoleCache& cache() const { return *cache_; }

    // How a material with diffuse albedo `albedo` splits its light, per channel: the far
    // fraction w, and the gain by which the walk's reflectance exceeds the albedo. On an
    // instance the cache does not cover, w = 0 and gain 1: the wavelength mode there.
    struct Split {
        RGB w{0}, gain{1};
    };
    Split split(const SurfaceHit& hit, const RGB& albedo) const;
    // E_far, E_T and k at a surface point of a covered instance: interpolated between the
    // samples, or (where none reaches) from the octree.
    FarValue farLight(const SurfaceHit& hit, const Vec3& ng, const RGB& albedo) const;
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
