#include "hybrid_method.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>

namespace dermis {

namespace {
RGB diffuseAlbedo(const RGB& baseColor) {
    return isFinite(baseColor) ? glm::clamp(baseColor, RGB(0), RGB(1)) : RGB(0);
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
        const int material = world_.instanceMaterial(i);
        const MaterialDesc& mat = world_.material(material);
        const float radius = nearRadius(mat);
        const size_t slot = tableSlot(material);
        if (!tables_[slot]) {
            auto t = std::make_unique<FarFractionTable>();
            for (int k = 0; k <= FarFractionTable::kSize; ++k) {
                const float a = float(k) / FarFractionTable::kSize;
                const RGB w =
                    farFractionOf(DipoleProfile(dipoleMediumFromMaterial(mat, RGB(a))), radius);
                for (int c = 0; c < 3; ++c)
                    t->w[c][k] = w[c];
            }
            tables_[slot] = std::move(t);
        }
        // Each sample's value depends on that sample alone: the same for any thread count.
        const std::vector<IrradianceSample>& samples = tree->samples();
        std::vector<RGB> value(samples.size());
        const float maxSolidAngle = cache_->maxSolidAngle();
        tbb::parallel_for(size_t(0), samples.size(), [&](size_t s) {
            const IrradianceSample& at = samples[s];
            const DipoleProfile profile(dipoleMediumFromMaterial(mat, diffuseAlbedo(at.albedo)));
            value[s] = tree->farIrradiance(at.p, at.n, profile, radius, maxSolidAngle);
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

RGB HybridMethod::FarFractionTable::at(const RGB& albedo) const {
    RGB out;
    for (int c = 0; c < 3; ++c) {
        const float x = std::clamp(albedo[c], 0.0f, 1.0f) * kSize;
        const int k = std::min(int(x), kSize - 1);
        out[c] = w[c][k] + (x - float(k)) * (w[c][k + 1] - w[c][k]);
    }
    return out;
}

const HybridMethod::FarFractionTable* HybridMethod::table(int material) const {
    return tables_[tableSlot(material)].get();
}

RGB HybridMethod::farFraction(const SurfaceHit& hit, const RGB& albedo) const {
    if (!cache_->covers(hit.instance)) return RGB(0);
    // A face's own material may differ from its instance's: no table is built for it.
    if (const FarFractionTable* t = table(hit.material)) return t->at(diffuseAlbedo(albedo));
    const MaterialDesc& mat = world_.material(hit.material);
    return farFractionOf(DipoleProfile(dipoleMediumFromMaterial(mat, diffuseAlbedo(albedo))),
                         nearRadius(mat));
}

RGB HybridMethod::farIrradiance(const SurfaceHit& hit, const Vec3& ng, const RGB& albedo) const {
    if (!cache_->covers(hit.instance)) return RGB(0);
    RGB far;
    if (fields_[hit.instance]->interpolate(hit.p, hit.ns, &far)) return far;
    const MaterialDesc& mat = world_.material(hit.material);
    const DipoleProfile profile(dipoleMediumFromMaterial(mat, diffuseAlbedo(albedo)));
    return cache_->farIrradiance(hit.instance, hit.p, ng, profile, nearRadius(mat));
}

void HybridMethod::adjustSurface(const SurfaceHit& hit, const ShadingContext& ctx,
                                 ShadedSurface& surf) const {
    const RGB w = farFraction(hit, surf.baseColor);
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
    const RGB w = farFraction(v.hit, v.surface.baseColor);
    if (!(maxComponent(w) > 0)) return ev;
    const RGB albedo = diffuseAlbedo(v.surface.baseColor);
    const RGB far = farIrradiance(v.hit, v.ctx.ng, albedo);
    ev.emitted = v.surface.bsdf.layerTransmittanceOut() * w * albedo * far * kInvPi;
    DERMIS_DCHECK(isFinite(ev.emitted));
    return ev;
}

} // namespace dermis
