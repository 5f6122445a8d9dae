// Volumetric random-walk subsurface scattering (the reference method): inside a
// skin mesh, per-channel sigma_a and sigma_s (isotropic phase), distances
// sampled on one colour channel and weighted by the one-sample MIS average of
// all three (Cycles and Arnold do the same), so the estimate is unbiased for
// every channel.
#pragma once

#include "shading/material.h"
#include "world.h"

namespace dermis {

class Rng;

struct Medium {
    RGB sigmaS{0}, sigmaT{1}; // per scene unit
    float eta = 1;            // relative index: the boundary reflects light back inside
};

// Coefficients from a material: measured ones (per mm) when the material says
// so, else the diffuse albedo and mean free path mapped with the fit of Chiang
// et al. 2016, as production renderers do. `albedo` is the surface colour at the hit.
Medium mediumFromMaterial(const ScatteringParams& p, const RGB& albedo);

struct WalkResult {
    SurfaceHit exit; // where the path leaves the medium
    Vec3 exitNormal; // geometric normal at the exit, pointing out of the medium
    RGB weight{0};   // throughput of the walk (transmittance and albedo, MIS-weighted)
    int steps = 0;
};

// Walks from `entry` (a surface hit) into the medium along `dirIn` (pointing
// inside). At the boundary the path is reflected back inside with the
// dielectric Fresnel probability for the medium's eta (total internal
// reflection included), else it leaves. False when the path is absorbed or
// runs out of steps.
bool randomWalk(const World& world, const SurfaceHit& entry, const Vec3& dirIn, const Medium& m,
                Rng& rng, WalkResult* out, int maxSteps = 1024);

} // namespace dermis
