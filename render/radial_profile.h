// A radial exit profile of a subsurface medium, per colour channel: how the light that enters
// at a point leaves the surface around it. The irradiance octree weights by it
// (IrradianceTree::farIrradiance); the hybrid mode splits light into near and far by it. Made
// from the dipole (render/dipole.h) or from the engine's own random walk (render/walk_profile.h).
#pragma once

#include "core/math.h"

namespace dermis {

class RadialProfile {
  public:
    virtual ~RadialProfile() = default;
    // Exitance per unit area at distance r from the point of entry, per unit of entering flux.
    virtual RGB rd(float r) const = 0;
    // The fraction of all the light that leaves that leaves within `radius` of the point of
    // entry (0 to 1; 1 where nothing leaves at all).
    virtual RGB fractionWithin(float radius) const = 0;
    // Light crossing a thin part: exitance per unit area at distance r from where it entered the
    // other face, per unit of entering flux (integrated over a flat far face: the part's
    // transmittance).
    virtual RGB transmissionDensity(float r) const = 0;
    // The share of the reflectance a part keeps when it is thin enough to let `transmittance`
    // through (what it transmits no longer comes back): 1 for a thick one.
    virtual RGB reflectanceKept(const RGB& transmittance) const = 0;
};

} // namespace dermis
