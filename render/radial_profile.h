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
};

} // namespace dermis
