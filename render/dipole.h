// The dipole diffusion profile (Jensen et al. 2001) and the hierarchical
// evaluation of Jensen & Buhler 2002: irradiance samples over a surface,
// clustered in an octree, summed with an error-controlled traversal.
// The renderer's `sss-dipole` mode drives it through render/dipole_cache.h.
#pragma once

#include "core/math.h"
#include "radial_profile.h"

#include <vector>

namespace dermis {

// Per colour channel, all in inverse scene units.
struct DipoleMedium {
    RGB sigmaSPrime{1}, sigmaA{0.01f};
    float eta = 1.4f;
};

class DipoleProfile final : public RadialProfile {
  public:
    explicit DipoleProfile(const DipoleMedium& m);
    // Diffuse reflectance R_d(r) per unit area at distance r from the point of entry.
    RGB rd(float r) const override;
    // reflectanceWithin(radius) / totalReflectance().
    RGB fractionWithin(float radius) const override;
    // Through a thin part, the profile at the distance through (Jensen et al.'s translucency):
    // R_d(r); and the lit face keeps all its reflectance (the dipole has no slab).
    RGB transmissionDensity(float r) const override { return rd(r); }
    RGB reflectanceKept(const RGB&) const override { return RGB(1); }
    // Total diffuse reflectance: the integral of R_d over the plane, in closed form.
    RGB totalReflectance() const;
    // The part of it that leaves within `radius` of the point of entry (closed form too:
    // r dr = d dd turns each pole's term into a derivative of e^(-s_tr d) / d).
    RGB reflectanceWithin(float radius) const;
    RGB reducedAlbedo() const { return alphaPrime_; }

  private:
    RGB alphaPrime_, sigmaTr_, zr_, zv_;
    float A_;
};

// Fresnel diffuse reflectance F_dr (Egan & Hilgeman fit, as Jensen et al. use).
float fresnelDiffuseReflectance(float eta);

// The reduced albedo alpha' per channel whose total diffuse reflectance (the
// closed form) is `reflectance`, for the boundary of index eta (bisection;
// the total grows monotonically with alpha'). Reflectance is clamped to what
// alpha' in [0, 1] can give.
RGB dipoleAlbedoForReflectance(const RGB& reflectance, float eta);

struct IrradianceSample {
    Vec3 p;
    float area;
    RGB irradiance;
    Vec3 n{0};     // outward shading normal there (0: not known)
    RGB albedo{0}; // the surface's diffuse albedo there
};

// An octree of irradiance samples. Evaluates M_o(x) = sum R_d(|x - p_i|) E_i A_i,
// using a node's aggregate where its solid angle seen from x, A_node / d^2, is
// below `maxSolidAngle` (Jensen & Buhler's criterion).
class IrradianceTree {
  public:
    IrradianceTree(std::vector<IrradianceSample> samples, int leafSize = 8);
    RGB radiantExitance(const Vec3& x, const DipoleProfile& profile, float maxSolidAngle,
                        int* nodesVisited = nullptr) const;
    // The light that reaches x from afar (FarLight), over the samples outside the near region:
    // those within `nearRadius` of x that face the side of x's normal n are near (the walls of
    // a crease), the far side of a thin part is not (a sample without a normal, or a cluster,
    // is near within a quarter radius of x's tangent plane).
    // - On x's side, the mean of E_i weighted by R(|x - p_i|) A_i and by the cosine between the
    //   sample's normal (a cluster's mean normal) and n: uniform irradiance gives itself back.
    //   Per channel, where nothing is far, the mean over every sample; zero without samples.
    // - The far side of a thin part, at any distance: the sum of E_i A_i times the profile's
    //   transmission density at |x - p_i| (not a mean: a part that ends transmits less).
    struct FarLight {
        RGB beyond{0};        // the mean on x's side
        RGB transmitted{0};   // exitance at x of the light that crossed
        RGB throughWeight{0}; // the same with every E_i 1: the part's transmittance
    };
    FarLight farIrradiance(const Vec3& x, const Vec3& n, const RadialProfile& profile,
                           float nearRadius, float maxSolidAngle) const;
    // The exact sum over every sample (for tests and for small clouds).
    RGB bruteForce(const Vec3& x, const DipoleProfile& profile) const;
    size_t size() const { return samples_.size(); }
    // The samples, in the tree's order (the non-finite ones removed).
    const std::vector<IrradianceSample>& samples() const { return samples_; }

  private:
    // Sums in double: a cloud sampled sparsely over huge triangles has areas and powers
    // beyond float's range (a sum of them must not become infinite, nor 0 x inf a NaN).
    struct Node {
        Vec3 bmin, bmax, centroid; // centroid weighted by area x luminance of irradiance
        double area = 0;
        glm::dvec3 power{0}; // sum of E_i A_i
        Vec3 normal{0}; // area-weighted mean of the samples' normals (shorter where they differ)
        int child[8];
        int first = 0, count = 0; // leaf range into samples_
        bool leaf = true;
    };
    int build(int first, int count, int depth);
    // Calls f(position, normal, area, irradiance x area (double), cluster) for each sample or
    // cluster (its centroid and mean normal)
    // that the solid-angle criterion lets stand for its samples, seen from x; returns the
    // nodes seen.
    template <class F> int visit(const Vec3& x, float maxSolidAngle, F&& f) const;
    std::vector<IrradianceSample> samples_;
    std::vector<Node> nodes_;
    int leafSize_;
};

} // namespace dermis
