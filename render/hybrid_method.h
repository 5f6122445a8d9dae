// The hybrid mode: the wavelength technique for light that leaves the skin near where it
// entered, and a coarse dipole irradiance cache for the rest.
//
// The dipole profile R_d of the material's medium says how much of its diffuse reflectance
// leaves within a near radius of the point of entry (DipoleProfile::reflectanceWithin) and
// how much further away: w, per channel (about half of red and a twentieth of blue for the
// default skin at 2 mm). The near part stays the surface's own diffuse layer, shaded with
// the per-channel normal maps, sharpened by what the far part of the profile had blurred
// into them (HybridMethod::adjustSurface); the far part is the irradiance the cache holds
// beyond that radius (IrradianceTree::farIrradiance, a mean weighted by R_d), leaving as a
// Lambertian exit through the specular layer:
//   L = (1 - w) L_near + (1 - E(mu_o)) w albedo E_far / pi.
// E_far is a weighted mean, so under uniform light it is the local irradiance, and the mode
// gives the wavelength mode's image: it cannot reflect more than the wavelength mode does
// there. What it adds is light across shadow edges, curvature wider than the near radius and
// the far side of thin parts (ears, nostrils: within the radius, what faces the other way is
// far; the walls of a crease, facing the same side, are near).
//
// Cost: E_far is computed once per cache sample when the method is made (with the albedo
// there) and interpolated between samples at a path vertex (far_irradiance.h); w comes from
// a table per material over a channel's albedo. A vertex then costs a few hash-grid look-ups.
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
    static DipoleSettings coarseCache() {
        DipoleSettings s;
        s.sampleSpacingMm = 1;
        s.maxSolidAngle = 0.1f;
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

    // w per channel for a material with diffuse albedo `albedo` (0 where the cache has no
    // samples of the instance: the wavelength mode there).
    RGB farFraction(const SurfaceHit& hit, const RGB& albedo) const;
    // E_far at a surface point of a covered instance: interpolated between the samples, or
    // (where none reaches) from the octree.
    RGB farIrradiance(const SurfaceHit& hit, const Vec3& ng, const RGB& albedo) const;
    // Seconds spent on the far irradiance at the samples, and the memory it holds.
    double precomputeSeconds() const { return precomputeSeconds_; }
    size_t fieldBytes() const;

  private:
    // w over a channel's albedo for one material (its medium's coefficients in a channel
    // depend on that channel's albedo alone: mediumFromMaterial), linear between 257 albedos.
    struct FarFractionTable {
        static constexpr int kSize = 256;
        std::array<std::array<float, kSize + 1>, 3> w;
        RGB at(const RGB& albedo) const;
    };
    float nearRadius(const MaterialDesc& mat) const;
    size_t tableSlot(int material) const;
    const FarFractionTable* table(int material) const;

    const World& world_;
    std::unique_ptr<DipoleCache> cache_;
    float nearRadiusMm_;
    std::vector<std::unique_ptr<FarFractionTable>> tables_;   // by material + 1; null: not built
    std::vector<std::unique_ptr<FarIrradianceField>> fields_; // by instance; null: no samples
    double precomputeSeconds_ = 0;
};

} // namespace dermis
