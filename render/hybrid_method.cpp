#include "hybrid_method.h"

#include <algorithm>

namespace dermis {

namespace {
RGB diffuseAlbedo(const RGB& baseColor) {
    return isFinite(baseColor) ? glm::clamp(baseColor, RGB(0), RGB(1)) : RGB(0);
}
float nearRadius(const MaterialDesc& mat, float nearRadiusMm) {
    return std::max(nearRadiusMm, 0.0f) * std::max(mat.scattering.unitsPerMm, 1e-9f);
}

// 1 - (what leaves within the radius) / (all that leaves), per channel.
RGB farFractionOf(const DipoleProfile& profile, float radius) {
    const RGB total = profile.totalReflectance(), within = profile.reflectanceWithin(radius);
    RGB w(0);
    for (int c = 0; c < 3; ++c)
        w[c] = total[c] > 0 ? std::clamp(1 - within[c] / total[c], 0.0f, 1.0f) : 0.0f;
    return w;
}
} // namespace

RGB HybridMethod::farFraction(const SurfaceHit& hit, const RGB& albedo) const {
    if (!cache_->covers(hit.instance)) return RGB(0);
    const MaterialDesc& mat = world_.material(hit.material);
    return farFractionOf(DipoleProfile(dipoleMediumFromMaterial(mat, albedo)),
                         nearRadius(mat, nearRadiusMm_));
}

void HybridMethod::adjustSurface(const SurfaceHit& hit, const ShadingContext& ctx,
                                 ShadedSurface& surf) const {
    const RGB w = farFraction(hit, diffuseAlbedo(surf.baseColor));
    if (!(maxComponent(w) > 0)) return;
    // A channel's own map (the technique's) is the relief's normal blurred by that channel's
    // whole profile, near part and far part: n_map ~ (1 - w) n_near + w n_mesh, the far part
    // having averaged the relief away. The near part keeps its own, sharper normal
    // n_near ~ n_map - w n_mesh (the factor 1 / (1 - w) capped at 4, so that a map's noise is
    // not blown up), and so the mesoscale detail of the wavelength mode. One normal for every
    // channel is not such a map: it stays as it is.
    const bool channelMaps = surf.bsdf.perChannel();
    Vec3 n[3];
    for (int k = 0; k < 3; ++k) {
        const Vec3& map = surf.bsdf.diffuseNormal(k);
        n[k] = channelMaps ? safeNormalize(map - std::min(w[k], 0.75f) * ctx.ns, ctx.ns) : map;
    }
    surf.bsdf.reshapeDiffuse(RGB(1) - w, n);
}

SubsurfaceEvent HybridMethod::scatter(const SubsurfaceVertex& v, Rng&, PathCounters&) const {
    SubsurfaceEvent ev;
    if (!cache_->covers(v.hit.instance)) return ev;
    const RGB albedo = diffuseAlbedo(v.surface.baseColor);
    const MaterialDesc& mat = world_.material(v.hit.material);
    const DipoleProfile profile(dipoleMediumFromMaterial(mat, albedo));
    const float radius = nearRadius(mat, nearRadiusMm_);
    const RGB w = farFractionOf(profile, radius);
    if (maxComponent(w) <= 0) return ev;
    const RGB far = cache_->farIrradiance(v.hit.instance, v.hit.p, v.ctx.ng, profile, radius);
    ev.emitted = v.surface.bsdf.layerTransmittanceOut() * w * albedo * far * kInvPi;
    DERMIS_DCHECK(isFinite(ev.emitted));
    return ev;
}

} // namespace dermis
