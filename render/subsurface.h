// How light that passes a skin material's specular layer travels in the medium below it: a
// strategy that the path tracer (render/integrator.h) asks at every path vertex whose
// material's mode is a subsurface mode. One class per method, each in its own file:
//   random_walk.h    sss-randomwalk   volumetric random walk (the reference)
//   dipole_method.h  sss-dipole       Jensen-Buhler hierarchical dipole
//   hybrid_method.h  hybrid           wavelength normals near, a coarse dipole cache far
//
// Boundary conventions, the same for every method and for the diffuse layer of the surface
// modes (shading/bsdf.h): light leaving the medium towards wo passes the layers with
// Bsdf::layerTransmittanceOut() (1 - E(mu_o)); light entering it from wi passes
// Bsdf::layerTransmittanceIn(wi) ((1 - E(mu_i)) / (1 - E_avg)); both about the surface's
// shading normal, oriented outward. So the modes differ only in the transport inside.
#pragma once

#include "counters.h"
#include "world.h"

namespace dermis {

class Rng;

// A path vertex on a material whose transport is a subsurface method.
struct SubsurfaceVertex {
    const SurfaceHit& hit;
    const ShadingContext& ctx;    // ng and ns face wo: the outside of the medium
    const ShadedSurface& surface; // its Bsdf is the specular layer alone
    float coneWidth = 0;          // the path's ray cone there (texture footprints)
};

// What a method did at a vertex.
struct SubsurfaceEvent {
    enum class Kind {
        Surface,  // the path goes on by sampling the vertex's own Bsdf
        Exited,   // the path went through the medium and goes on from `exit` with `exitBsdf`
        Absorbed, // the path ends here
    };
    Kind kind = Kind::Surface;
    RGB emitted{0}; // radiance towards wo the method estimated itself (added before `weight`)
    RGB weight{1};  // multiplies the path's throughput
    SurfaceHit exit;
    Bsdf exitBsdf;
};

class SubsurfaceMethod {
  public:
    virtual ~SubsurfaceMethod() = default;
    // Called once the vertex is shaded, before the path tracer uses its Bsdf (light sample,
    // continuation): a method that keeps part of the surface's own diffuse layer scales it
    // here, and returns the radiance towards wo it estimates itself for the rest (added to the
    // path as the surface's own emission is). The modes that replace the diffuse layer have
    // none to change: they do their work in scatter().
    virtual RGB adjustSurface(const SurfaceHit&, const ShadingContext&, ShadedSurface&) const {
        return RGB(0);
    }
    virtual SubsurfaceEvent scatter(const SubsurfaceVertex& v, Rng& rng,
                                    PathCounters& counters) const = 0;
};

} // namespace dermis
