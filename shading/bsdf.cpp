#include "bsdf.h"

#include "core/rng.h"
#include "core/sampling.h"

#include <array>
#include <mutex>

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace dermis {

constexpr float kMinAlpha = 1e-3f;

namespace microfacet {

float beckmannD(float cosThetaH, float m) {
    if (cosThetaH <= 0) return 0;
    m = std::max(m, kMinAlpha);
    const float c2 = cosThetaH * cosThetaH;
    const float tan2 = (1 - c2) / c2;
    const float e = std::exp(-tan2 / (m * m));
    return e / (kPi * m * m * c2 * c2);
}

float ggxD(float cosThetaH, float alpha) {
    if (cosThetaH <= 0) return 0;
    alpha = std::max(alpha, kMinAlpha);
    const float a2 = alpha * alpha;
    const float c2 = cosThetaH * cosThetaH;
    const float d = c2 * (a2 - 1) + 1;
    return a2 / (kPi * d * d);
}

float ggxLambda(float cosTheta, float alpha) {
    alpha = std::max(alpha, kMinAlpha);
    const float c2 = std::max(cosTheta * cosTheta, 1e-12f);
    const float tan2 = std::max(0.0f, (1 - c2) / c2);
    return 0.5f * (-1 + std::sqrt(1 + alpha * alpha * tan2));
}

RGB schlick(const RGB& f0, float c) {
    const float m = clamp01(1 - c);
    const float m5 = (m * m) * (m * m) * m;
    return f0 + (RGB(1) - f0) * m5;
}

static float beckmannMix(const SpecularLobe& l, float cosH) {
    const float d1 = beckmannD(cosH, l.alpha);
    return l.weight2 > 0 ? (1 - l.weight2) * d1 + l.weight2 * beckmannD(cosH, l.alpha2) : d1;
}

// Lobe value without the Fresnel factor's colour: returns f cos / F, and c = wo.h.
static float lobeNoFresnel(const SpecularLobe& l, const Vec3& wo, const Vec3& wi, float* c) {
    if (wo.z <= 0 || wi.z <= 0) return 0;
    const Vec3 hs = wo + wi;
    const float len2 = glm::dot(hs, hs);
    if (!(len2 > 1e-12f)) return 0;
    const Vec3 h = hs / std::sqrt(len2);
    *c = std::max(glm::dot(wo, h), 1e-6f);
    if (l.model == SpecularModel::KelemenBeckmann) {
        // d'Eon & Luebke 2007: rho_s D F cos_i / |wo + wi|^2, and |wo + wi|^2 = 4 (wo.h)^2.
        return l.scale * beckmannMix(l, h.z) * wi.z / len2;
    }
    if (l.model == SpecularModel::GGX) {
        const float g2 = 1.0f / (1 + ggxLambda(wo.z, l.alpha) + ggxLambda(wi.z, l.alpha));
        return l.scale * ggxD(h.z, l.alpha) * g2 / (4 * wo.z);
    }
    return 0;
}

RGB lobeEvalLocal(const SpecularLobe& l, const Vec3& wo, const Vec3& wi) {
    float c = 1;
    const float v = lobeNoFresnel(l, wo, wi, &c);
    return v > 0 ? v * schlick(l.f0, c) : RGB(0);
}

float lobePdfLocal(const SpecularLobe& l, const Vec3& wo, const Vec3& wi) {
    if (wo.z <= 0 || wi.z <= 0) return 0;
    const Vec3 h = safeNormalize(wo + wi, Vec3(0, 0, 1));
    const float c = glm::dot(wo, h);
    if (c <= 0) return 0;
    if (l.model == SpecularModel::KelemenBeckmann) return beckmannMix(l, h.z) * h.z / (4 * c);
    if (l.model == SpecularModel::GGX) {
        const float g1 = 1.0f / (1 + ggxLambda(wo.z, l.alpha));
        return g1 * ggxD(h.z, l.alpha) / (4 * wo.z);
    }
    return 0;
}

Vec3 lobeSampleLocal(const SpecularLobe& l, const Vec3& wo, Vec3 u) {
    Vec3 h;
    if (l.model == SpecularModel::KelemenBeckmann) {
        const float m = std::max(l.weight2 > 0 && u.z < l.weight2 ? l.alpha2 : l.alpha, kMinAlpha);
        const float tan2 = -m * m * std::log(std::max(1 - u.x, 1e-12f));
        const float cosT = 1 / std::sqrt(1 + tan2);
        const float sinT = safeSqrt(1 - cosT * cosT);
        const float phi = kTwoPi * u.y;
        h = Vec3(sinT * std::cos(phi), sinT * std::sin(phi), cosT);
    } else {
        // Visible normals (Heitz 2018).
        const float a = std::max(l.alpha, kMinAlpha);
        const Vec3 vh = glm::normalize(Vec3(a * wo.x, a * wo.y, std::max(wo.z, 1e-6f)));
        const float lensq = vh.x * vh.x + vh.y * vh.y;
        const Vec3 t1 = lensq > 0 ? Vec3(-vh.y, vh.x, 0) / std::sqrt(lensq) : Vec3(1, 0, 0);
        const Vec3 t2 = glm::cross(vh, t1);
        const float r = std::sqrt(u.x), phi = kTwoPi * u.y;
        const float p1 = r * std::cos(phi);
        float p2 = r * std::sin(phi);
        const float s = 0.5f * (1 + vh.z);
        p2 = (1 - s) * safeSqrt(1 - p1 * p1) + s * p2;
        const Vec3 nh = p1 * t1 + p2 * t2 + safeSqrt(1 - p1 * p1 - p2 * p2) * vh;
        h = safeNormalize(Vec3(a * nh.x, a * nh.y, std::max(0.0f, nh.z)), Vec3(0, 0, 1));
    }
    return 2 * glm::dot(wo, h) * h - wo;
}

namespace {
// Directional albedo tables: T0 = int f cos / F with F = 1, T1 = the same
// weighted by (1 - wo.h)^5, over mu and alpha; E = F0 (T0 - T1) + T1.
constexpr int kMu = 32, kAlpha = 32;
struct AlbedoTable {
    float t0[kAlpha][kMu], t1[kAlpha][kMu];
    float avg0[kAlpha], avg1[kAlpha];
};

// Each roughness row draws from its own stream, so that the rows are built in parallel and the
// table is the same for any thread count.
void buildTable(SpecularModel model, AlbedoTable& t) {
    // A jittered kGrid x kGrid grid over the sampling square: the integrand is smooth in both
    // dimensions, so this is far more accurate than as many samples stratified in one.
    constexpr int kGrid = 16, kSamples = kGrid * kGrid;
    tbb::parallel_for(0, kAlpha, [&](int a) {
        Rng rng(model == SpecularModel::GGX ? 7 : 3, 11 + uint64_t(a));
        SpecularLobe l;
        l.model = model;
        l.alpha = std::max(float(a) / (kAlpha - 1), kMinAlpha);
        l.f0 = RGB(1);
        for (int m = 0; m < kMu; ++m) {
            const float mu = std::max(float(m) / (kMu - 1), 1e-3f);
            const Vec3 wo(safeSqrt(1 - mu * mu), 0, mu);
            double s0 = 0, s1 = 0;
            for (int i = 0; i < kSamples; ++i) {
                const Vec3 u((float(i % kGrid) + rng.next()) / kGrid,
                             (float(i / kGrid) + rng.next()) / kGrid, rng.next());
                const Vec3 wi = lobeSampleLocal(l, wo, u);
                const float p = lobePdfLocal(l, wo, wi);
                if (!(p > 0) || wi.z <= 0) continue;
                float c = 1;
                const float v = lobeNoFresnel(l, wo, wi, &c) / p;
                const float w5 = std::pow(1 - c, 5.0f);
                s0 += v;
                s1 += v * w5;
            }
            t.t0[a][m] = float(std::min(s0 / kSamples, 1.0));
            t.t1[a][m] = float(std::min(s1 / kSamples, 1.0));
        }
        double g0 = 0, g1 = 0; // 2 int E(mu) mu dmu, trapezoid
        for (int m = 0; m + 1 < kMu; ++m) {
            const float mu0 = float(m) / (kMu - 1), mu1 = float(m + 1) / (kMu - 1);
            g0 += (t.t0[a][m] * mu0 + t.t0[a][m + 1] * mu1) * 0.5 * (mu1 - mu0);
            g1 += (t.t1[a][m] * mu0 + t.t1[a][m + 1] * mu1) * 0.5 * (mu1 - mu0);
        }
        t.avg0[a] = float(2 * g0);
        t.avg1[a] = float(2 * g1);
    });
}

// Built on first use, each model's own: a scene of preview surfaces (GGX) never pays for the
// skin's (Kelemen-Beckmann) table.
const AlbedoTable& table(SpecularModel model) {
    static AlbedoTable tables[2];
    static std::once_flag once[2];
    const int k = model == SpecularModel::GGX ? 1 : 0;
    std::call_once(once[k], [k] {
        // Isolated: while it waits for its rows, this thread must not take up another task of
        // an enclosing parallel loop (a render pass's), which could come back here.
        tbb::this_task_arena::isolate([k] {
            buildTable(k ? SpecularModel::GGX : SpecularModel::KelemenBeckmann, tables[k]);
        });
    });
    return tables[k];
}

void tableCoords(float v, int n, int* i0, float* f) {
    const float x = clamp01(v) * (n - 1);
    *i0 = std::min(int(x), n - 2);
    *f = x - *i0;
}
} // namespace

void prepareAlbedoTable(SpecularModel model) {
    if (model != SpecularModel::None) (void)table(model);
}

RGB directionalAlbedo(SpecularModel model, float mu, float alpha, const RGB& f0, float scale) {
    if (model == SpecularModel::None) return RGB(0);
    const AlbedoTable& t = table(model);
    int a, m;
    float fa, fm;
    tableCoords(alpha, kAlpha, &a, &fa);
    tableCoords(mu, kMu, &m, &fm);
    auto bilerp = [&](const float(&tab)[kAlpha][kMu]) {
        return (1 - fa) * ((1 - fm) * tab[a][m] + fm * tab[a][m + 1]) +
               fa * ((1 - fm) * tab[a + 1][m] + fm * tab[a + 1][m + 1]);
    };
    const float t0 = bilerp(t.t0), t1 = bilerp(t.t1);
    return glm::min(RGB(1), scale * (f0 * (t0 - t1) + RGB(t1)));
}

RGB averageAlbedo(SpecularModel model, float alpha, const RGB& f0, float scale) {
    if (model == SpecularModel::None) return RGB(0);
    const AlbedoTable& t = table(model);
    int a;
    float fa;
    tableCoords(alpha, kAlpha, &a, &fa);
    const float t0 = (1 - fa) * t.avg0[a] + fa * t.avg0[a + 1];
    const float t1 = (1 - fa) * t.avg1[a] + fa * t.avg1[a + 1];
    return glm::min(RGB(1), scale * (f0 * (t0 - t1) + RGB(t1)));
}

} // namespace microfacet

Vec3 bendShadingNormal(const Vec3& nIn, const Vec3& ng, const Vec3& wo) {
    Vec3 n = safeNormalize(nIn, ng);
    constexpr float kMinCos = 0.02f;
    const float dg = glm::dot(n, ng);
    if (dg < kMinCos) n = safeNormalize(n + ng * (kMinCos - dg), ng);
    const float dv = glm::dot(n, wo);
    if (dv < kMinCos) n = safeNormalize(n + wo * (kMinCos - dv), ng);
    return n;
}

void Bsdf::setGeometry(const Vec3& ng, const Vec3& wo) {
    ng_ = ng;
    wo_ = wo;
}

void Bsdf::setDiffuse(const RGB& albedo, const Vec3 normals[3], bool perChannel) {
    // The clamp below would turn a NaN albedo into no diffuse at all: a hidden defect.
    DERMIS_DCHECK(isFinite(albedo));
    albedo_ = glm::clamp(albedo, RGB(0), RGB(1));
    hasDiffuse_ = maxComponent(albedo_) > 0;
    perChannel_ = perChannel;
    for (int k = 0; k < 3; ++k)
        dn_[k] = bendShadingNormal(normals[perChannel ? k : 0], ng_, wo_);
    // Three equal normals are one normal: the result is then bit-identical to single-normal
    // shading.
    if (perChannel_ && dn_[0] == dn_[1] && dn_[1] == dn_[2]) perChannel_ = false;
}

void Bsdf::reshapeDiffuse(const RGB& scale, const Vec3 normals[3]) {
    DERMIS_DCHECK(isFinite(scale));
    setDiffuse(albedo_ * (isFinite(scale) ? glm::clamp(scale, RGB(0), RGB(1)) : RGB(1)), normals,
               true);
    finalize();
}

void Bsdf::setSpecular(const SpecularLobe& lobe) {
    spec_ = lobe;
    spec_.n = bendShadingNormal(lobe.n, ng_, wo_);
    if (spec_.scale <= 0 || maxComponent(spec_.f0) <= 0) spec_.model = SpecularModel::None;
}

void Bsdf::setClearcoat(float weight, float alpha, const Vec3& n) {
    coatWeight_ = clamp01(weight);
    coatAlpha_ = alpha;
    coatN_ = bendShadingNormal(n, ng_, wo_);
}

static SpecularLobe coatLobe(float alpha, const Vec3& n) {
    SpecularLobe l;
    l.model = SpecularModel::GGX;
    l.alpha = alpha;
    l.f0 = RGB(0.04f); // UsdPreviewSurface clearcoat: ior 1.5
    l.n = n;
    return l;
}

void Bsdf::finalize() {
    if (spec_.model != SpecularModel::None) {
        const float muO = glm::dot(spec_.n, wo_);
        specEo_ =
            microfacet::directionalAlbedo(spec_.model, muO, spec_.alpha, spec_.f0, spec_.scale);
        specEavg_ = microfacet::averageAlbedo(spec_.model, spec_.alpha, spec_.f0, spec_.scale);
        if (spec_.weight2 > 0) {
            const RGB e2 = microfacet::directionalAlbedo(spec_.model, muO, spec_.alpha2, spec_.f0,
                                                         spec_.scale);
            const RGB a2 =
                microfacet::averageAlbedo(spec_.model, spec_.alpha2, spec_.f0, spec_.scale);
            specEo_ = (1 - spec_.weight2) * specEo_ + spec_.weight2 * e2;
            specEavg_ = (1 - spec_.weight2) * specEavg_ + spec_.weight2 * a2;
        }
    }
    if (coatWeight_ > 0) {
        const float muO = glm::dot(coatN_, wo_);
        coatEo_ =
            coatWeight_ *
            microfacet::directionalAlbedo(SpecularModel::GGX, muO, coatAlpha_, RGB(0.04f), 1).x;
        coatEavg_ = coatWeight_ *
                    microfacet::averageAlbedo(SpecularModel::GGX, coatAlpha_, RGB(0.04f), 1).x;
    }
    const float below = 1 - coatEo_;
    float pd = hasDiffuse_ ? luminance(albedo_ * (RGB(1) - specEo_)) * below : 0;
    float ps = spec_.model != SpecularModel::None ? luminance(specEo_) * below : 0;
    float pc = coatEo_;
    const float total = pd + ps + pc;
    if (total <= 0) {
        lobeProb_[0] = 1;
        lobeProb_[1] = lobeProb_[2] = 0;
        return;
    }
    // Floors keep every present lobe reachable by BSDF sampling.
    if (spec_.model != SpecularModel::None) ps = std::max(ps, 0.1f * total);
    if (coatWeight_ > 0) pc = std::max(pc, 0.1f * total);
    if (hasDiffuse_) pd = std::max(pd, 0.05f * total);
    const float sum = pd + ps + pc;
    lobeProb_[0] = pd / sum;
    lobeProb_[1] = ps / sum;
    lobeProb_[2] = pc / sum;
    if (perChannel_) {
        const float a = albedo_.x + albedo_.y + albedo_.z;
        for (int k = 0; k < 3; ++k)
            channelPick_[k] = a > 0 ? albedo_[k] / a : 1.0f / 3;
    }
}

RGB Bsdf::specularTransmittanceIn(float muI) const {
    if (spec_.model == SpecularModel::None) return RGB(1);
    RGB eI = microfacet::directionalAlbedo(spec_.model, muI, spec_.alpha, spec_.f0, spec_.scale);
    if (spec_.weight2 > 0)
        eI = (1 - spec_.weight2) * eI +
             spec_.weight2 * microfacet::directionalAlbedo(spec_.model, muI, spec_.alpha2, spec_.f0,
                                                           spec_.scale);
    return (RGB(1) - eI) / glm::max(RGB(1) - specEavg_, RGB(1e-4f));
}

float Bsdf::coatTransmittanceIn(float muI) const {
    if (coatWeight_ <= 0) return 1;
    const float eI =
        coatWeight_ *
        microfacet::directionalAlbedo(SpecularModel::GGX, muI, coatAlpha_, RGB(0.04f), 1).x;
    return (1 - eI) / std::max(1 - coatEavg_, 1e-4f);
}

RGB Bsdf::layerTransmittanceOut() const {
    return mediumExit_ ? RGB(1) : (RGB(1) - specEo_) * (1 - coatEo_);
}

RGB Bsdf::layerTransmittanceIn(const Vec3& wi) const {
    if (glm::dot(wi, ng_) <= 0) return RGB(0);
    const float muSpec = std::max(glm::dot(spec_.n, wi), 0.0f);
    const float muCoat = std::max(glm::dot(coatN_, wi), 0.0f);
    return specularTransmittanceIn(muSpec) * coatTransmittanceIn(muCoat);
}

Bsdf Bsdf::mediumExit(const Vec3& n) const {
    Bsdf b = *this;
    b.mediumExit_ = true;
    b.albedo_ = RGB(1);
    b.hasDiffuse_ = true;
    b.perChannel_ = false;
    b.dn_[0] = b.dn_[1] = b.dn_[2] = bendShadingNormal(n, ng_, n);
    b.lobeProb_[0] = 1;
    b.lobeProb_[1] = b.lobeProb_[2] = 0;
    return b;
}

RGB Bsdf::eval(const Vec3& wi, float* pdfOut) const {
    if (pdfOut) *pdfOut = 0;
    if (glm::dot(wi, ng_) <= 0 || glm::dot(wo_, ng_) <= 0) return RGB(0);
    RGB result(0);
    float pdf = 0;
    RGB below(1); // what the layers above pass down, for wo and wi
    if (mediumExit_) {
        below = layerTransmittanceIn(wi);
    } else {
        if (coatWeight_ > 0) {
            const Frame f(coatN_);
            const SpecularLobe l = coatLobe(coatAlpha_, coatN_);
            const Vec3 lo = f.toLocal(wo_), li = f.toLocal(wi);
            result += coatWeight_ * microfacet::lobeEvalLocal(l, lo, li);
            pdf += lobeProb_[2] * microfacet::lobePdfLocal(l, lo, li);
            below *= (1 - coatEo_) * coatTransmittanceIn(std::max(li.z, 0.0f));
        }
        if (spec_.model != SpecularModel::None) {
            const Frame f(spec_.n);
            const Vec3 lo = f.toLocal(wo_), li = f.toLocal(wi);
            result += below * microfacet::lobeEvalLocal(spec_, lo, li);
            pdf += lobeProb_[1] * microfacet::lobePdfLocal(spec_, lo, li);
            if (hasDiffuse_)
                below *= (RGB(1) - specEo_) * specularTransmittanceIn(std::max(li.z, 0.0f));
        }
    }
    if (hasDiffuse_) {
        RGB d;
        float pd = 0;
        if (perChannel_) {
            for (int k = 0; k < 3; ++k) {
                const float c = std::max(0.0f, glm::dot(dn_[k], wi));
                d[k] = albedo_[k] * kInvPi * c;
                pd += channelPick_[k] * c * kInvPi;
            }
        } else {
            const float c = std::max(0.0f, glm::dot(dn_[0], wi));
            d = albedo_ * (kInvPi * c);
            pd = c * kInvPi;
        }
        result += below * d;
        pdf += lobeProb_[0] * pd;
    }
    DERMIS_DCHECK(isFinite(result) && std::isfinite(pdf) && pdf >= 0);
    if (pdfOut) *pdfOut = pdf;
    return result;
}

float Bsdf::pdf(const Vec3& wi) const {
    float p = 0;
    eval(wi, &p);
    return p;
}

bool Bsdf::sample(const Vec3 u, BsdfSample* out) const {
    if (glm::dot(wo_, ng_) <= 0) return false;
    Vec3 wi;
    float uc = u.z;
    bool glossy = false;
    if (uc < lobeProb_[0]) {
        uc /= std::max(lobeProb_[0], 1e-12f);
        int k = 0;
        if (perChannel_) {
            if (uc >= channelPick_[0]) k = uc < channelPick_[0] + channelPick_[1] ? 1 : 2;
        }
        wi = Frame(dn_[k]).toWorld(sampleCosineHemisphere(Vec2(u.x, u.y)));
    } else if (uc < lobeProb_[0] + lobeProb_[1]) {
        uc = (uc - lobeProb_[0]) / std::max(lobeProb_[1], 1e-12f);
        // A microfacet sample below its lobe's horizon has no density there (lobePdfLocal is 0
        // below it): kept, it would be weighted by the other lobes' pdf alone, too bright.
        const Frame f(spec_.n);
        const Vec3 local = microfacet::lobeSampleLocal(spec_, f.toLocal(wo_), Vec3(u.x, u.y, uc));
        if (!(local.z > 0)) return false;
        wi = f.toWorld(local);
        glossy = true;
    } else {
        const Frame f(coatN_);
        const Vec3 local = microfacet::lobeSampleLocal(coatLobe(coatAlpha_, coatN_), f.toLocal(wo_),
                                                       Vec3(u.x, u.y, 0));
        if (!(local.z > 0)) return false;
        wi = f.toWorld(local);
        glossy = true;
    }
    wi = safeNormalize(wi, ng_);
    float pdf = 0;
    const RGB f = eval(wi, &pdf);
    if (!(pdf > 0) || !isFinite(f)) return false;
    out->wi = wi;
    out->pdf = pdf;
    out->weight = f / pdf;
    out->specular = glossy;
    DERMIS_DCHECK(isFinite(out->weight));
    return isFinite(out->weight);
}

RGB Bsdf::albedoEstimate() const {
    const float below = 1 - coatEo_;
    RGB a = hasDiffuse_ ? albedo_ * (RGB(1) - specEo_) * below : RGB(0);
    return a + specEo_ * below + RGB(coatEo_);
}

} // namespace dermis
