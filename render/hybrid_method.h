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
// the far side of thin parts (ears, nostrils: the near region ends a quarter radius off the
// tangent plane). It is estimated at every skin vertex of a path, as the other methods are.
#pragma once

#include "dipole_cache.h"
#include "subsurface.h"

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
    HybridMethod(const World& world, std::unique_ptr<DipoleCache> cache, float nearRadiusMm)
        : world_(world), cache_(std::move(cache)), nearRadiusMm_(nearRadiusMm) {}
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

  private:
    const World& world_;
    std::unique_ptr<DipoleCache> cache_;
    float nearRadiusMm_;
};

} // namespace dermis
