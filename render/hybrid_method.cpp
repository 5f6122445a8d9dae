#include "hybrid_method.h"

#include "walk_profile.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>

namespace dermis {

namespace {
RGB diffuseAlbedo(const RGB& baseColor) {
    return isFinite(baseColor) ? glm::clamp(baseColor, RGB(0), RGB(1)) : RGB(0);
}

// Calls f(profile) with the radial profile of `mat`'s medium at `albedo`: the engine's own walk
// (tabulated for an index-matched boundary, as the albedo route's is), else the dipole.
template <class F> auto withProfile(const MaterialDesc& mat, const RGB& albedo, F&& f) {
    const Medium medium = mediumFromMaterial(mat.scattering, albedo);
    if (WalkProfile::tabulates(medium)) return f(WalkProfile(medium));
    return f(DipoleProfile(dipoleMediumFromMaterial(mat, albedo)));
}

// The split for one albedo: the far fraction w from the medium's profile, and the gain
// R / albedo, R being the walk's own reflectance where the walk is tabulated (the albedo
// route's fit gives it within a few per cent of the albedo; the hybrid approximates the walk,
// so it reflects what the walk does); the dipole's media keep the albedo (gain 1).
HybridMethod::Split splitOf(const MaterialDesc& mat, const RGB& albedo, float radius) {
    auto farFraction = [radius](const RadialProfile& p) {
        return glm::clamp(RGB(1) - p.fractionWithin(radius), RGB(0), RGB(1));
    };
    HybridMethod::Split split;
    const Medium medium = mediumFromMaterial(mat.scattering, albedo);
    if (!WalkProfile::tabulates(medium)) {
        split.w = farFraction(DipoleProfile(dipoleMediumFromMaterial(mat, albedo)));
        return split;
    }
    const WalkProfile walk(medium);
    split.w = farFraction(walk);
    const RGB reflectance = walk.totalReflectance();
    for (int c = 0; c < 3; ++c)
        if (albedo[c] > 1e-3f) split.gain[c] = std::clamp(reflectance[c] / albedo[c], 0.5f, 2.0f);
    return split;
}

FarValue farValue(const IrradianceTree::FarLight& light, const RadialProfile& profile) {
    return {light.beyond, light.transmitted, profile.reflectanceKept(light.throughWeight)};
}
} // namespace

size_t HybridMethod::tableSlot(int material) const {
    // Any index out of range is the fallback material (World::material), slot 0.
    return material >= 0 && material < world_.materialCount() ? size_t(material) + 1 : 0;
}

float HybridMethod::nearRadius(const MaterialDesc& mat) const {
    return std::max(nearRadiusMm_, 0.0f) * std::max(mat.scattering.unitsPerMm, 1e-9f);
}

HybridMethod::HybridMethod(const World& world, std::unique_ptr<DipoleCache> cache,
                           float nearRadiusMm)
    : world_(world), cache_(std::move(cache)), nearRadiusMm_(nearRadiusMm) {
    const auto t0 = std::chrono::steady_clock::now();
    tables_.resize(size_t(world_.materialCount()) + 1);
    fields_.resize(size_t(world_.instanceCount()));
    for (int i = 0; i < world_.instanceCount(); ++i) {
        const IrradianceTree* tree = cache_->tree(i);
        if (!tree) continue;
        const int material = cache_->scaleMaterial(i);
        const MaterialDesc& mat = world_.material(material);
        const float radius = nearRadius(mat);
        const size_t slot = tableSlot(material);
        if (!tables_[slot]) {
            auto t = std::make_unique<SplitTable>();
            for (int k = 0; k <= SplitTable::kSize; ++k) {
                const float a = float(k) / SplitTable::kSize;
                const Split split = splitOf(mat, RGB(a), radius);
                for (int c = 0; c < 3; ++c) {
                    t->w[c][k] = split.w[c];
                    t->gain[c][k] = split.gain[c];
                }
            }
            tables_[slot] = std::move(t);
        }
        // Each sample's value depends on that sample alone: the same for any thread count.
        const std::vector<IrradianceSample>& samples = tree->samples();
        std::vector<FarValue> value(samples.size());
        const float maxSolidAngle = cache_->maxSolidAngle();
        tbb::parallel_for(size_t(0), samples.size(), [&](size_t s) {
            const IrradianceSample& at = samples[s];
            value[s] =
                withProfile(mat, diffuseAlbedo(at.albedo), [&](const RadialProfile& profile) {
                    return farValue(tree->farIrradiance(at.p, at.n, profile, radius, maxSolidAngle),
                                    profile);
                });
        });
        fields_[i] = std::make_unique<FarIrradianceField>(samples, value);
    }
    precomputeSeconds_ =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

HybridMethod::~HybridMethod() = default;

size_t HybridMethod::fieldBytes() const {
    size_t b = 0;
    for (const auto& f : fields_)
        b += f ? f->bytes() : 0;
    return b;
}

HybridMethod::Split HybridMethod::SplitTable::at(const RGB& albedo) const {
    Split out;
    for (int c = 0; c < 3; ++c) {
        const float x = std::clamp(albedo[c], 0.0f, 1.0f) * kSize;
        const int k = std::min(int(x), kSize - 1);
        const float f = x - float(k);
        out.w[c] = w[c][k] + f * (w[c][k + 1] - w[c][k]);
        out.gain[c] = gain[c][k] + f * (gain[c][k + 1] - gain[c][k]);
    }
    return out;
}

const HybridMethod::SplitTable* HybridMethod::table(int material) const {
    return tables_[tableSlot(material)].get();
}

HybridMethod::Split HybridMethod::split(const SurfaceHit& hit, const RGB& albedo) const {
    if (!cache_->covers(hit.instance)) return {};
    // A face's own material may differ from its instance's: no table is built for it.
    if (const SplitTable* t = table(hit.material)) return t->at(diffuseAlbedo(albedo));
    const MaterialDesc& mat = world_.material(hit.material);
    return splitOf(mat, diffuseAlbedo(albedo), nearRadius(mat));
}

FarValue HybridMethod::farLight(const SurfaceHit& hit, const Vec3& ng, const RGB& albedo) const {
    if (!cache_->covers(hit.instance)) return {};
    FarValue far;
    if (fields_[hit.instance]->interpolate(hit.p, hit.ns, &far)) return far;
    const MaterialDesc& mat = world_.material(hit.material);
    return withProfile(mat, diffuseAlbedo(albedo), [&](const RadialProfile& profile) {
        return farValue(cache_->farIrradiance(hit.instance, hit.p, ng, profile, nearRadius(mat)),
                        profile);
    });
}

RGB HybridMethod::adjustSurface(const SurfaceHit& hit, const ShadingContext& ctx,
                                ShadedSurface& surf) const {
    const Split sp = split(hit, surf.baseColor);
    const RGB& w = sp.w;
    if (!(maxComponent(w) > 0)) return RGB(0);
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
    const RGB albedo = diffuseAlbedo(surf.baseColor);
    const FarValue far = farLight(hit, ctx.ng, albedo);
    surf.bsdf.reshapeDiffuse((RGB(1) - w) * sp.gain * far.kept, n);
    const RGB emitted = surf.bsdf.layerTransmittanceOut() *
                        (w * sp.gain * far.kept * albedo * far.beyond + far.transmitted) * kInvPi;
    DERMIS_DCHECK(isFinite(emitted));
    return emitted;
}

} // namespace dermis
