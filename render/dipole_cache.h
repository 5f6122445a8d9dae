// The `sss-dipole` mode's scene pass (Jensen & Buhler 2002): irradiance samples
// spread over every skin instance's surface, one octree per instance, and the
// radiant exitance M_o(x) they give at a shading point through the dipole
// profile of the material there.
//
// Boundary conventions are the random walk's (render/subsurface.h), so the two
// references differ only in how light travels inside: light enters through
// the skin's specular layer (the caller weights by 1 - E_spec), the profile's
// boundary term uses the material's eta, and light leaves as a Lambertian
// exit, L_o = (1 - E_spec(w_o)) M_o / pi.
#pragma once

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
    float maxSolidAngle = 0.05f;  // octree error criterion (steradians)
};

// Irradiance at a surface point with normal n, from the caller (the renderer's
// direct lighting). `rng` is private to the sample, so the pass is deterministic.
using IrradianceFn = std::function<RGB(const SurfaceHit& at, const Vec3& n, Rng& rng)>;

struct DipoleCacheStats {
    size_t samples = 0;
    double seconds = 0;
    float spacingUsed = 0; // scene units
};

class DipoleCache {
  public:
    // Samples every instance whose material is skin. `seed` fixes the sample positions
    // and the irradiance estimates.
    DipoleCache(const World& world, const DipoleSettings& settings, const IrradianceFn& irradiance,
                uint64_t seed);
    ~DipoleCache();

    // M_o at p on `instance` through the medium of material `mat` with diffuse albedo `albedo`
    // there. Zero for an instance without samples.
    RGB radiantExitance(int instance, const Vec3& p, const MaterialDesc& mat,
                        const RGB& albedo) const;
    const DipoleCacheStats& stats() const { return stats_; }

  private:
    std::vector<std::unique_ptr<IrradianceTree>> trees_; // per instance, null when not skin
    float maxSolidAngle_;
    DipoleCacheStats stats_;
};

// The dipole medium of a skin material at a point: the same coefficients the random walk
// uses (mediumFromMaterial), with sigma_s' = sigma_s (isotropic phase).
DipoleMedium dipoleMediumFromMaterial(const MaterialDesc& mat, const RGB& albedo);

} // namespace dermis
