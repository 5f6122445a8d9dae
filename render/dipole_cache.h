// The `sss-dipole` mode's scene pass (Jensen & Buhler 2002): irradiance samples
// spread over every skin instance's surface, one octree per instance, and the
// radiant exitance M_o(x) they give at a shading point through the dipole
// profile of the material there.
//
// Boundary conventions are the random walk's (render/subsurface.h), and so is the medium
// (the same sigma_s, sigma_a and eta), so the two references differ only in how light
// travels inside: the irradiance samples take what passes the skin's specular layer at the
// sample, about its outward shading normal (the caller's IrradianceFn), the profile's
// boundary term uses the medium's eta, and light leaves as a Lambertian exit through the
// layer, L_o = (1 - E(mu_o)) M_o / pi (dipole_method.h).
#pragma once

#include "counters.h"
#include "dipole.h"
#include "world.h"

#include <functional>
#include <memory>
#include <string>

namespace dermis {

class Rng;

struct DipoleSettings {
    float sampleSpacingMm = 0.5f; // mean distance between irradiance samples
    size_t maxSamples = 4000000;  // the spacing widens (with a warning) beyond this
    int irradianceRays = 16;      // light samples per irradiance sample
    // Cosine-distributed samples per irradiance sample (MIS with the light samples); each
    // carries a path with `indirect`. The octree sums hundreds of samples per shading point,
    // so a few each are enough for the interreflected light.
    int bounceRays = 4;
    float maxSolidAngle = 0.05f; // octree error criterion (steradians)
    // Sample density where it matters: within focusRadiusMm of the points the camera sees, the
    // samples are sampleSpacingMm apart; elsewhere farSpacingFactor times that (the exitance
    // there reaches the image only through interreflection). The renderer finds the points
    // with a coarse grid of camera rays.
    float focusRadiusMm = 10;
    float farSpacingFactor = 4;
    // Interreflected light in the irradiance (a path traced from each cosine sample, as the
    // random walk's paths carry it; skin seen by those paths is shaded as a diffuse surface
    // of its albedo). Off: direct light only.
    bool indirect = true;
};

// Irradiance that enters the medium at a surface point, and the diffuse albedo there, from
// the caller (the path tracer's PathTracer::layerIrradiance). `rng` is private to the sample,
// so the pass is deterministic; `counters` are the pass's own.
struct LayerIrradiance {
    RGB irradiance{0}, albedo{0};
};
using IrradianceFn =
    std::function<LayerIrradiance(const SurfaceHit& at, Rng& rng, PathCounters& counters)>;

struct DipoleCacheStats {
    size_t samples = 0, focusSamples = 0; // all, and those at the fine spacing
    double seconds = 0;
    float spacingUsed = 0; // scene units (the fine one)
    PathCounters counters; // rays the irradiance pass traced
};

class DipoleCache {
  public:
    // Samples the triangles whose material `sampled(material)` accepts (those whose mode is
    // sss-dipole), densely near the `focus` points (world space; empty: densely everywhere).
    // An instance's spacing comes from its most used accepted material (scaleMaterial).
    // `seed` fixes the sample positions and the irradiance estimates.
    DipoleCache(const World& world, const DipoleSettings& settings, const IrradianceFn& irradiance,
                uint64_t seed, const std::function<bool(int material)>& sampled,
                const std::vector<Vec3>& focus = {});
    ~DipoleCache();

    // M_o at p on `instance` through the medium of material `mat` with diffuse albedo `albedo`
    // there. Zero for an instance without samples.
    RGB radiantExitance(int instance, const Vec3& p, const MaterialDesc& mat,
                        const RGB& albedo) const;
    // The light reaching p on `instance` from beyond `nearRadius` (scene units) through
    // `profile`: IrradianceTree::farIrradiance, with n the surface normal at p (nothing on an
    // instance without samples).
    IrradianceTree::FarLight farIrradiance(int instance, const Vec3& p, const Vec3& n,
                                           const RadialProfile& profile, float nearRadius) const;
    // Whether `instance` has samples.
    bool covers(int instance) const {
        return instance >= 0 && size_t(instance) < trees_.size() && trees_[instance];
    }
    const DipoleCacheStats& stats() const { return stats_; }
    // The samples of `instance` (null without samples) and the octree's error criterion.
    const IrradianceTree* tree(int instance) const {
        return covers(instance) ? trees_[instance].get() : nullptr;
    }
    float maxSolidAngle() const { return maxSolidAngle_; }
    // The material whose scale set `instance`'s spacing (-1: the instance is not sampled).
    int scaleMaterial(int instance) const {
        return instance >= 0 && size_t(instance) < scaleMaterials_.size()
                   ? scaleMaterials_[instance]
                   : -1;
    }

  private:
    std::vector<std::unique_ptr<IrradianceTree>> trees_; // per instance, null when not skin
    std::vector<int> scaleMaterials_;                    // per instance
    float maxSolidAngle_;
    DipoleCacheStats stats_;
};

// The dipole medium of a skin material at a point: exactly the random walk's medium
// (mediumFromMaterial): sigma_s' = sigma_s (isotropic phase), sigma_a = sigma_t - sigma_s,
// the same eta. Its total reflectance is then the dipole's own prediction for that medium,
// not the albedo an asset names: the difference is part of what the study measures.
DipoleMedium dipoleMediumFromMaterial(const MaterialDesc& mat, const RGB& albedo);

} // namespace dermis
