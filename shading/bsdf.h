// The layered reflectance model shared by every Dermis material: a diffuse base
// whose colour channels may each have their own shading normal (the
// wavelength-dependent normal maps), a specular lobe (Kelemen/Szirmay-Kalos
// with Beckmann for skin, GGX with height-correlated Smith for
// UsdPreviewSurface), and an optional GGX clearcoat.
//
// Energy: each layer passes to the one below only what it does not reflect,
// with the reciprocal factor (1 - E(mu_o)) (1 - E(mu_i)) / (1 - E_avg) of
// Kelemen & Szirmay-Kalos 2001, where E is the layer's directional albedo
// (tabulated once at start-up). So the whole model never reflects more than 1.
//
// eval() returns f(wo, wi) times the cosine term, per colour channel: with
// per-channel normals the cosine differs between channels, so the integrator
// must not multiply by a cosine of its own.
#pragma once

#include "core/math.h"

namespace dermis {

enum class SpecularModel { None, KelemenBeckmann, GGX };

struct SpecularLobe {
    SpecularModel model = SpecularModel::None;
    Vec3 n{0, 0, 1};
    float alpha = 0.3f;  // Beckmann m, or GGX alpha (= roughness^2)
    float alpha2 = 0.3f; // second Beckmann lobe (skin), mixed by weight2
    float weight2 = 0.0f;
    RGB f0{0.028f};     // Schlick reflectance at normal incidence (F90 = 1)
    float scale = 1.0f; // rho_s for skin, 1 for UsdPreviewSurface
};

struct BsdfSample {
    Vec3 wi;
    RGB weight; // eval / pdf
    float pdf = 0;
    bool specular = false; // sampled from a glossy lobe (for heuristics, not delta)
};

class Bsdf {
  public:
    // ng: geometric normal on the side of wo. Lobe normals are bent, if needed,
    // so that they face wo and lie above the geometric surface.
    Bsdf() = default;
    void setGeometry(const Vec3& ng, const Vec3& wo);
    // One normal per colour channel (perChannel == false: n[0] for all).
    void setDiffuse(const RGB& albedo, const Vec3 normals[3], bool perChannel);
    void setSpecular(const SpecularLobe& lobe);
    void setClearcoat(float weight, float alpha, const Vec3& n);
    // Call once after the set* calls: computes the layer albedos and lobe weights.
    void finalize();
    // After finalize(): multiplies the diffuse albedo by `scale` (each channel clamped to
    // [0, 1]), gives each channel the normal `normals[k]` and finalizes again (a mode that
    // keeps only part of the diffuse layer, shaded otherwise).
    void reshapeDiffuse(const RGB& scale, const Vec3 normals[3]);

    RGB eval(const Vec3& wi, float* pdf) const;
    float pdf(const Vec3& wi) const;
    bool sample(const Vec3 u, BsdfSample* out) const;

    // Hemispherical albedo estimate for the albedo AOV.
    RGB albedoEstimate() const;

    // The layers above the diffuse base (specular, clearcoat) as a boundary for light that
    // enters or leaves a medium below them, with the reciprocal coupling of the diffuse
    // term: light leaving towards wo keeps (1 - E(mu_o)) of each layer; light arriving from
    // wi passes (1 - E(mu_i)) / (1 - E_avg). So a subsurface method and the diffuse layer
    // see the same boundary, and a medium of total albedo A reflects A (1 - E(mu_o)) under
    // uniform light, as the diffuse layer of albedo A does.
    RGB layerTransmittanceOut() const;
    RGB layerTransmittanceIn(const Vec3& wi) const;
    // The exit of a medium below this Bsdf's layers, at the same point: a Lambertian lobe of
    // albedo 1 about the outward normal n, times layerTransmittanceIn(wi); no reflection off
    // the layers themselves (that light never entered the medium).
    Bsdf mediumExit(const Vec3& n) const;
    bool isBlack() const {
        return !hasDiffuse_ && spec_.model == SpecularModel::None && coatWeight_ <= 0;
    }
    const Vec3& geometricNormal() const { return ng_; }
    const Vec3& diffuseNormal(int k) const { return dn_[k]; }
    bool perChannel() const { return perChannel_; }
    const SpecularLobe& specular() const { return spec_; }

  private:
    Vec3 ng_{0, 0, 1}, wo_{0, 0, 1};
    bool hasDiffuse_ = false, perChannel_ = false;
    RGB albedo_{0};
    Vec3 dn_[3];
    float channelPick_[3] = {1, 0, 0}; // probability of sampling around each diffuse normal
    SpecularLobe spec_;
    float coatWeight_ = 0, coatAlpha_ = 0.1f;
    Vec3 coatN_{0, 0, 1};
    // Per-hit layer albedos for wo (E(mu_o)) and their cosine-weighted averages.
    RGB specEo_{0}, specEavg_{0};
    float coatEo_ = 0, coatEavg_ = 0;
    float lobeProb_[3] = {1, 0, 0}; // diffuse, specular, clearcoat
    bool mediumExit_ = false;       // see mediumExit(): the layers transmit only
    RGB specularTransmittanceIn(float muI) const;
    float coatTransmittanceIn(float muI) const;
};

// Microfacet pieces, exposed for the tests.
namespace microfacet {
float beckmannD(float cosThetaH, float m);
float ggxD(float cosThetaH, float alpha);
float ggxLambda(float cosTheta, float alpha);
RGB schlick(const RGB& f0, float cosTheta);
// Directional albedo of a lobe with F0 (F90 = 1) and scale, from the tables.
RGB directionalAlbedo(SpecularModel model, float mu, float alpha, const RGB& f0, float scale);
RGB averageAlbedo(SpecularModel model, float alpha, const RGB& f0, float scale);
// Builds the model's albedo table now (once per process; the two look-ups above build it on
// first use otherwise), in parallel: before the render passes, so they never wait on it.
void prepareAlbedoTable(SpecularModel model);
// The bare lobe f(wo, wi) cos(theta_i) with no layering, in the lobe's frame (n = +z).
RGB lobeEvalLocal(const SpecularLobe& lobe, const Vec3& wo, const Vec3& wi);
float lobePdfLocal(const SpecularLobe& lobe, const Vec3& wo, const Vec3& wi);
Vec3 lobeSampleLocal(const SpecularLobe& lobe, const Vec3& wo, Vec3 u);
} // namespace microfacet

// Bends a shading normal so that it faces wo and stays above the geometric
// surface: a normal map pointing below the surface at grazing angles would
// otherwise give black or NaN pixels.
Vec3 bendShadingNormal(const Vec3& n, const Vec3& ng, const Vec3& wo);

} // namespace dermis
