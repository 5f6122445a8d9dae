// A surface hit turned into what shading needs: the shading frame seen from a direction, and
// the material evaluated there. Shared by the path tracer and the subsurface methods (which
// shade the points where light leaves a medium).
#pragma once

#include "world.h"

namespace dermis {

// Shading frame at a hit seen from wo (two-sided: ng and ns turned to wo's side), with the
// texture footprint of a ray cone of width `coneWidth` there.
ShadingContext makeShadingContext(const World& world, const SurfaceHit& hit, const Vec3& wo,
                                  float coneWidth);

// The hit's material in `mode` (already resolved: see ShadingOptions::modeFor), its inputs
// reading the mesh's primvars there where they are bound to them.
void shadeHit(const World& world, const SurfaceHit& hit, const ShadingContext& ctx,
              ShadingMode mode, NormalMapChoice normalMap, ShadedSurface* out);

} // namespace dermis
