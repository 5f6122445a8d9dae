#include "material.h"

#include "core/image.h"
#include "core/names.h"

namespace dermis {

bool setMeasuredSkin(const std::string& name, ScatteringParams* p) {
    if (name == "skin1") {
        p->sigmaSPrimeMm = RGB(0.74f, 0.88f, 1.01f);
        p->sigmaAMm = RGB(0.032f, 0.17f, 0.48f);
    } else if (name == "skin2") {
        p->sigmaSPrimeMm = RGB(1.09f, 1.59f, 1.79f);
        p->sigmaAMm = RGB(0.013f, 0.070f, 0.145f);
    } else {
        return false;
    }
    p->useCoefficients = true;
    return true;
}

namespace {
const EnumName<ShadingMode> kShadingModeNames[] = {
    {ShadingMode::Wavelength, "wavelength"}, {ShadingMode::NormalMap, "normal-map"},
    {ShadingMode::Geometry, "geometry"},     {ShadingMode::SssRandomWalk, "sss-randomwalk"},
    {ShadingMode::SssDipole, "sss-dipole"},  {ShadingMode::Hybrid, "hybrid"},
};
const EnumName<NormalMapChoice> kNormalMapChoiceNames[] = {
    {NormalMapChoice::Specular, "specular"}, {NormalMapChoice::Red, "red"},
    {NormalMapChoice::Green, "green"},       {NormalMapChoice::Blue, "blue"},
    {NormalMapChoice::Base, "base"},
};
} // namespace

bool parseShadingMode(const std::string& s, ShadingMode* out) {
    return parseEnumName(kShadingModeNames, s, out);
}
const char* shadingModeName(ShadingMode m) {
    return enumName(kShadingModeNames, m);
}
std::string shadingModeNameList() {
    return enumNameList(kShadingModeNames);
}
bool parseNormalMapChoice(const std::string& s, NormalMapChoice* out) {
    return parseEnumName(kNormalMapChoiceNames, s, out);
}
const char* normalMapChoiceName(NormalMapChoice c) {
    return enumName(kNormalMapChoiceNames, c);
}
std::string normalMapChoiceNameList() {
    return enumNameList(kNormalMapChoiceNames);
}

bool isSubsurfaceMode(ShadingMode m) {
    return m == ShadingMode::SssRandomWalk || m == ShadingMode::SssDipole;
}

bool modelsMedium(ShadingMode m) {
    return isSubsurfaceMode(m) || m == ShadingMode::Hybrid;
}

MaterialDesc MaterialDesc::defaultSkin() {
    MaterialDesc m;
    m.name = "skin";
    m.type = MaterialType::Skin;
    m.diffuseColor.value = skin_defaults::kAlbedo;
    m.roughness.value = skin_defaults::kRoughness;
    m.ior.value = skin_defaults::kIor;
    m.specularIntensity.value = skin_defaults::kSpecularIntensity;
    return m;
}

MaterialDesc MaterialDesc::fallback() {
    MaterialDesc m;
    m.name = "fallback";
    return m;
}

bool hasDistinctChannelNormals(const MaterialDesc& m) {
    return !(m.diffuseNormal[0] == m.diffuseNormal[1] && m.diffuseNormal[1] == m.diffuseNormal[2]);
}

bool readsTangents(const MaterialDesc& m) {
    for (const NormalInput* n : {&m.normal, &m.diffuseNormal[0], &m.diffuseNormal[1],
                                 &m.diffuseNormal[2], &m.specularNormal})
        if (n->present() && n->space == NormalSpace::Tangent) return true;
    return false;
}

namespace {

float evalFloat(const FloatInput& in, const TextureStore& store,
                const std::vector<TextureHandle>& tex, const ShadingContext& ctx) {
    Vec4 v;
    if (in.texture >= 0 && size_t(in.texture) < tex.size())
        v = store.lookup(tex[in.texture], ctx.uv, ctx.uvFootprint);
    else if (!ctx.primvars.read(in.primvar, &v))
        return in.value;
    return v[std::clamp(in.channel, 0, 3)];
}

RGB evalColor(const ColorInput& in, const TextureStore& store,
              const std::vector<TextureHandle>& tex, const ShadingContext& ctx) {
    if (in.texture >= 0 && size_t(in.texture) < tex.size())
        return RGB(store.lookup(tex[in.texture], ctx.uv, ctx.uvFootprint));
    Vec4 v;
    return ctx.primvars.read(in.primvar, &v) ? RGB(v) : in.value;
}

// A normal map's texel value (already scaled to [-1, 1]) as a world-space normal.
Vec3 decodeNormal(Vec3 v, const NormalInput& in, const ShadingContext& ctx) {
    if (!isFinite(v)) return ctx.ns;
    Vec3 n;
    if (in.space == NormalSpace::Tangent) {
        v.x *= in.strength;
        v.y *= in.strength;
        n = ctx.tangent * v.x + ctx.bitangent * v.y + ctx.ns * v.z;
    } else {
        n = ctx.normalToWorld * v;
    }
    n = safeNormalize(n, ctx.ns);
    // A map authored for the other side of a two-sided surface: keep it on wo's side.
    if (glm::dot(n, ctx.ns) < 0 && in.space == NormalSpace::Object) n = -n;
    return n;
}

// Normal from a normal map, or the interpolated mesh normal when absent. Maps
// of the material's packed set are looked up there (the same path in every mode).
Vec3 evalNormal(const NormalInput& in, const TextureStore& store,
                const std::vector<TextureHandle>& tex, const ShadingContext& ctx,
                const MaterialDesc* m = nullptr, const MaterialRuntime* rt = nullptr) {
    if (in.texture < 0 || size_t(in.texture) >= tex.size()) return ctx.ns;
    if (rt && m && rt->packedNormals >= 0) {
        const int slot = rt->slot(*m, &in);
        Vec3 v;
        if (slot >= 0 &&
            store.lookupPacked(rt->packedNormals, ctx.uv, ctx.uvFootprint, slot, 1, &v))
            return decodeNormal(v, in, ctx);
    }
    return decodeNormal(Vec3(store.lookup(tex[in.texture], ctx.uv, ctx.uvFootprint)), in, ctx);
}

RGB clampColor(const RGB& c);

// The diffuse colour at the point, tinted by the vertex colour where no texture gives it.
RGB baseColorAt(const MaterialDesc& m, const TextureStore& store,
                const std::vector<TextureHandle>& tex, const ShadingContext& ctx) {
    RGB c = evalColor(m.diffuseColor, store, tex, ctx);
    Vec4 tint;
    if (m.diffuseColor.texture < 0 && m.tintByVertexColor &&
        ctx.primvars.read(kVertexColorSlot, &tint))
        c *= RGB(tint);
    return clampColor(c);
}

float clampFinite(float v, float lo, float hi, float fallback) {
    return std::isfinite(v) ? std::clamp(v, lo, hi) : fallback;
}

RGB clampColor(const RGB& c) {
    return isFinite(c) ? glm::clamp(c, RGB(0), RGB(1)) : RGB(0.18f);
}

void shadeSkin(const MaterialDesc& m, const TextureStore& store,
               const std::vector<TextureHandle>& tex, const ShadingContext& ctx,
               const ShadingOptions& o, ShadedSurface* out, const MaterialRuntime* rt) {
    const RGB albedo = baseColorAt(m, store, tex, ctx);
    out->baseColor = albedo;
    Vec3 dn[3];
    bool perChannel = false;
    Vec3 specN = ctx.ns;
    const ShadingMode mode = o.modeFor(m);
    switch (mode) {
    case ShadingMode::Geometry:
        dn[0] = ctx.ns;
        break;
    case ShadingMode::SssRandomWalk:
    case ShadingMode::SssDipole:
        // Only the specular layer is a surface here: it sees the true surface.
        dn[0] = ctx.ns;
        specN = evalNormal(m.specularNormal.present() ? m.specularNormal : m.normal, store, tex,
                           ctx, &m, rt);
        break;
    case ShadingMode::NormalMap: {
        const NormalInput* choice = &m.specularNormal;
        switch (o.normalMapChoice) {
        case NormalMapChoice::Red:
            choice = &m.diffuseNormal[0];
            break;
        case NormalMapChoice::Green:
            choice = &m.diffuseNormal[1];
            break;
        case NormalMapChoice::Blue:
            choice = &m.diffuseNormal[2];
            break;
        case NormalMapChoice::Base:
            choice = &m.normal;
            break;
        case NormalMapChoice::Specular:
            break;
        }
        if (!choice->present()) choice = m.specularNormal.present() ? &m.specularNormal : &m.normal;
        dn[0] = evalNormal(*choice, store, tex, ctx, &m, rt);
        specN = dn[0];
        break;
    }
    default: {
        Vec3 packed[4];
        if (rt && rt->packedNormals >= 0) {
            // One look-up for the whole set (see MaterialRuntime).
            const int first = rt->packedHasSpecular ? 1 : 0;
            if (store.lookupPacked(rt->packedNormals, ctx.uv, ctx.uvFootprint, 0, first + 3,
                                   packed)) {
                specN = rt->packedHasSpecular ? decodeNormal(packed[0], m.specularNormal, ctx)
                                              : evalNormal(m.normal, store, tex, ctx);
                for (int k = 0; k < 3; ++k)
                    dn[k] = decodeNormal(packed[first + k], m.diffuseNormal[k], ctx);
                perChannel = true;
                break;
            }
        }
        // The technique. A channel without its own map uses the ordinary map.
        specN = evalNormal(m.specularNormal.present() ? m.specularNormal : m.normal, store, tex,
                           ctx, &m, rt);
        perChannel = hasDistinctChannelNormals(m) && !(rt && rt->identicalDiffuseMaps);
        const int channels = perChannel ? 3 : 1;
        for (int k = 0; k < channels; ++k) {
            const NormalInput& in = m.diffuseNormal[k].present() ? m.diffuseNormal[k] : m.normal;
            dn[k] = evalNormal(in, store, tex, ctx, &m, rt);
        }
        break;
    }
    }
    // The subsurface modes replace the diffuse layer by light transport in the medium.
    const bool subsurface = isSubsurfaceMode(mode);
    out->bsdf.setDiffuse(subsurface ? RGB(0) : albedo, dn, perChannel && !subsurface);
    const float rho = clampFinite(evalFloat(m.specularIntensity, store, tex, ctx), 0, 1,
                                  skin_defaults::kSpecularIntensity);
    if (rho > 0) {
        SpecularLobe l;
        l.model = SpecularModel::KelemenBeckmann;
        l.n = specN;
        l.alpha =
            clampFinite(evalFloat(m.roughness, store, tex, ctx), 0, 1, skin_defaults::kRoughness);
        l.alpha2 = std::clamp(m.roughness2, 0.0f, 1.0f);
        l.weight2 = std::clamp(m.lobe2Weight, 0.0f, 1.0f);
        const float eta =
            clampFinite(evalFloat(m.ior, store, tex, ctx), 1.0f, 3.0f, skin_defaults::kIor);
        l.f0 = RGB(sqr((eta - 1) / (eta + 1)));
        l.scale = rho;
        out->bsdf.setSpecular(l);
    }
}

void shadePreview(const MaterialDesc& m, const TextureStore& store,
                  const std::vector<TextureHandle>& tex, const ShadingContext& ctx,
                  const ShadingOptions& o, ShadedSurface* out) {
    const RGB base = baseColorAt(m, store, tex, ctx);
    out->baseColor = base;
    const Vec3 n =
        o.modeFor(m) == ShadingMode::Geometry ? ctx.ns : evalNormal(m.normal, store, tex, ctx);
    const float rough = clampFinite(evalFloat(m.roughness, store, tex, ctx), 0, 1, 0.5f);
    const float eta = clampFinite(evalFloat(m.ior, store, tex, ctx), 1.0f, 3.0f, 1.5f);
    const float f0Ior = sqr((1 - eta) / (1 + eta));
    SpecularLobe l;
    l.model = SpecularModel::GGX;
    l.n = n;
    l.alpha = rough * rough;
    RGB diffuse = base;
    if (m.useSpecularWorkflow) {
        l.f0 = clampColor(evalColor(m.specularColor, store, tex, ctx));
    } else {
        const float metal = clampFinite(evalFloat(m.metallic, store, tex, ctx), 0, 1, 0);
        l.f0 = glm::mix(RGB(f0Ior), base, metal);
        diffuse = base * (1 - metal);
    }
    const Vec3 dn[3] = {n, n, n};
    out->bsdf.setDiffuse(diffuse, dn, false);
    out->bsdf.setSpecular(l);
    const float cc = clampFinite(evalFloat(m.clearcoat, store, tex, ctx), 0, 1, 0);
    if (cc > 0) {
        const float ccr =
            clampFinite(evalFloat(m.clearcoatRoughness, store, tex, ctx), 0, 1, 0.01f);
        out->bsdf.setClearcoat(cc, ccr * ccr, n);
    }
}

} // namespace

float evalOpacity(const MaterialDesc& m, const TextureStore& store,
                  const std::vector<TextureHandle>& textures, const ShadingContext& ctx) {
    if (m.opacity.texture < 0 && m.opacity.primvar < 0 && m.opacity.value >= 1) return 1;
    float a = clampFinite(evalFloat(m.opacity, store, textures, ctx), 0, 1, 1);
    if (m.opacityThreshold > 0) a = a < m.opacityThreshold ? 0.0f : 1.0f;
    return a;
}

int MaterialRuntime::slot(const MaterialDesc& m, const NormalInput* in) const {
    if (packedNormals < 0) return -1;
    const int first = packedHasSpecular ? 1 : 0;
    if (packedHasSpecular && in == &m.specularNormal) return 0;
    for (int k = 0; k < 3; ++k)
        if (in == &m.diffuseNormal[k]) return first + k;
    return -1;
}

MaterialRuntime prepareMaterial(const MaterialDesc& m, TextureStore& store,
                                const std::vector<TextureRef>& refs,
                                const std::vector<TextureHandle>& textures) {
    MaterialRuntime rt;
    // The specular layer's albedo table, built here rather than inside the first pass.
    microfacet::prepareAlbedoTable(m.type == MaterialType::Skin ? SpecularModel::KelemenBeckmann
                                                                : SpecularModel::GGX);
    if (m.type != MaterialType::Skin || !hasDistinctChannelNormals(m)) return rt;
    std::vector<TextureRef> set;
    const bool spec = m.specularNormal.present();
    if (spec) set.push_back(refs[m.specularNormal.texture]);
    for (const NormalInput& n : m.diffuseNormal) {
        if (!n.present() || !store.isValid(textures[n.texture])) return rt;
        set.push_back(refs[n.texture]);
    }
    if (spec && !store.isValid(textures[m.specularNormal.texture])) return rt;
    // Distinct files with the same texels and the same decoding are one map.
    auto same = [&](const NormalInput& a, const NormalInput& b) {
        const TextureRef &ra = refs[a.texture], &rb = refs[b.texture];
        if (a.space != b.space || a.strength != b.strength || ra.scale != rb.scale ||
            ra.bias != rb.bias ||
            applyUvTransform(ra, Vec2(0.3f, 0.7f)) != applyUvTransform(rb, Vec2(0.3f, 0.7f)) ||
            ra.flipV != rb.flipV || ra.wrapS != rb.wrapS || ra.wrapT != rb.wrapT)
            return false;
        if (ra.path == rb.path) return true;
        Image ia, ib;
        return readImage(ra.path, ia).ok && readImage(rb.path, ib).ok && ia.width == ib.width &&
               ia.height == ib.height && ia.channels == ib.channels && ia.pixels == ib.pixels;
    };
    if (same(m.diffuseNormal[0], m.diffuseNormal[1]) &&
        same(m.diffuseNormal[1], m.diffuseNormal[2])) {
        rt.identicalDiffuseMaps = true;
        return rt;
    }
    rt.packedNormals = store.addPacked(set);
    rt.packedHasSpecular = spec && rt.packedNormals >= 0;
    return rt;
}

void shadeSurface(const MaterialDesc& m, const TextureStore& store,
                  const std::vector<TextureHandle>& textures, const ShadingContext& ctx,
                  const ShadingOptions& options, ShadedSurface* out, const MaterialRuntime* rt) {
    out->bsdf = Bsdf();
    out->bsdf.setGeometry(ctx.ng, ctx.wo);
    if (m.type == MaterialType::Skin)
        shadeSkin(m, store, textures, ctx, options, out, rt);
    else
        shadePreview(m, store, textures, ctx, options, out);
    out->bsdf.finalize();
    const RGB e = evalColor(m.emissiveColor, store, textures, ctx);
    out->emission = isFinite(e) ? glm::max(e, RGB(0)) : RGB(0);
    out->opacity = evalOpacity(m, store, textures, ctx);
}

} // namespace dermis
