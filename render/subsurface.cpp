#include "subsurface.h"

#include "core/rng.h"
#include "core/sampling.h"

namespace dermis {

Medium mediumFromMaterial(const ScatteringParams& p, const RGB& albedo) {
    Medium m;
    const float unitsPerMm = std::max(p.unitsPerMm, 1e-12f);
    if (p.useCoefficients) {
        // Jensen et al. give reduced scattering; with an isotropic phase function sigma_s =
        // sigma_s'.
        m.sigmaS = glm::max(p.sigmaSPrimeMm, RGB(0)) / unitsPerMm;
        m.sigmaT = m.sigmaS + glm::max(p.sigmaAMm, RGB(0)) / unitsPerMm;
    } else {
        for (int c = 0; c < 3; ++c) {
            const float A = std::clamp(albedo[c], 0.001f, 0.999f);
            const float d = std::max(p.meanFreePathMm[c], 1e-4f) * unitsPerMm;
            const float alpha =
                1 - std::exp(-5.09406f * A + 2.61188f * A * A - 4.31805f * A * A * A);
            const float s = 1.9f - A + 3.5f * (A - 0.8f) * (A - 0.8f);
            m.sigmaT[c] = 1 / (d * s);
            m.sigmaS[c] = alpha * m.sigmaT[c];
        }
    }
    m.sigmaT = glm::max(m.sigmaT, RGB(1e-12f));
    // Measured media get the dielectric boundary. The albedo route stays index-matched: the
    // fit above inverts the albedo for such a boundary (as in production renderers), and with
    // internal reflection the skin would come out darker than its albedo.
    m.eta = p.useCoefficients && std::isfinite(p.eta) ? std::clamp(p.eta, 1.0f, 3.0f) : 1.0f;
    return m;
}

bool randomWalk(const World& world, const SurfaceHit& entry, const Vec3& dirIn, const Medium& m,
                Rng& rng, WalkResult* out, int maxSteps) {
    RGB weight(1);
    Ray ray;
    ray.o = offsetRayOrigin(entry.p, entry.pError, entry.ng, dirIn);
    ray.d = dirIn;
    for (int step = 0; step < maxSteps; ++step) {
        const int c = std::min(int(rng.next() * 3), 2);
        const float t = -std::log(std::max(1 - rng.next(), 1e-30f)) / m.sigmaT[c];
        ray.tMin = 0;
        ray.tMax = t;
        SurfaceHit hit;
        if (world.intersect(ray, &hit)) {
            // Left the medium before the sampled distance: probability T_c(t_hit) per channel.
            const RGB tr = glm::exp(-m.sigmaT * hit.t);
            const float pdf = (tr.x + tr.y + tr.z) / 3;
            if (!(pdf > 0)) return false;
            weight *= tr / pdf;
            const Vec3 outward = glm::dot(hit.ng, ray.d) > 0 ? hit.ng : -hit.ng;
            if (m.eta != 1 && rng.next() < fresnelDielectric(glm::dot(ray.d, outward), m.eta, 1)) {
                // Reflected back inside: mirror about the boundary and walk on.
                ray.d = ray.d - 2 * glm::dot(ray.d, outward) * outward;
                ray.o = offsetRayOrigin(hit.p, hit.pError, hit.ng, ray.d);
                continue;
            }
            out->exit = hit;
            out->exitNormal = outward;
            out->weight = weight;
            out->steps = step + 1;
            return isFinite(weight);
        }
        // Scatter at distance t.
        const RGB tr = glm::exp(-m.sigmaT * t);
        const RGB pdfs = m.sigmaT * tr;
        const float pdf = (pdfs.x + pdfs.y + pdfs.z) / 3;
        if (!(pdf > 0)) return false;
        weight *= m.sigmaS * tr / pdf;
        if (step > 16) {
            const float q = std::min(0.99f, maxComponent(weight));
            if (rng.next() >= q) return false;
            weight /= q;
        }
        if (!isFinite(weight) || maxComponent(weight) <= 0) return false;
        ray.o = ray.o + ray.d * t;
        ray.d = sampleUniformSphere(Vec2(rng.next(), rng.next()));
    }
    return false;
}

} // namespace dermis
