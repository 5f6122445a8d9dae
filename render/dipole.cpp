#include "dipole.h"

#include <algorithm>
#include <limits>

namespace dermis {

float fresnelDiffuseReflectance(float eta) {
    return -1.440f / (eta * eta) + 0.710f / eta + 0.668f + 0.0636f * eta;
}

namespace {
// Jensen et al. 2001, eq. 5 (the integral of R_d over the plane).
float totalReflectanceOf(float alphaPrime, float A) {
    const float root = std::sqrt(3 * std::max(0.0f, 1 - alphaPrime));
    return 0.5f * alphaPrime * (1 + std::exp(-4.0f / 3.0f * A * root)) * std::exp(-root);
}
float boundaryTerm(float eta) {
    const float fdr = fresnelDiffuseReflectance(std::max(eta, 1.0f));
    return (1 + fdr) / (1 - fdr);
}
} // namespace

DipoleProfile::DipoleProfile(const DipoleMedium& m) {
    A_ = boundaryTerm(m.eta);
    for (int c = 0; c < 3; ++c) {
        const float sp = std::max(m.sigmaSPrime[c], 1e-12f), sa = std::max(m.sigmaA[c], 0.0f);
        const float st = sp + sa;
        alphaPrime_[c] = sp / st;
        sigmaTr_[c] = std::sqrt(3 * sa * st);
        zr_[c] = 1 / st;
        zv_[c] = zr_[c] * (1 + 4 * A_ / 3);
    }
}

RGB DipoleProfile::rd(float r) const {
    RGB out;
    const float r2 = r * r;
    for (int c = 0; c < 3; ++c) {
        const float s = sigmaTr_[c];
        // z (1 + s d) e^(-s d) / d^3, which is 0 (not inf x 0) where d^3 overflows.
        auto pole = [s](float z, float d) {
            const float d3 = d * d * d;
            return d3 < kInfinity ? z * (1 + s * d) * std::exp(-s * d) / d3 : 0.0f;
        };
        out[c] = alphaPrime_[c] / (4 * kPi) *
                 (pole(zr_[c], std::sqrt(r2 + zr_[c] * zr_[c])) +
                  pole(zv_[c], std::sqrt(r2 + zv_[c] * zv_[c])));
    }
    return out;
}

RGB DipoleProfile::totalReflectance() const {
    RGB out;
    for (int c = 0; c < 3; ++c)
        out[c] = totalReflectanceOf(alphaPrime_[c], A_);
    return out;
}

RGB DipoleProfile::reflectanceWithin(float radius) const {
    // 2 pi int_0^R z (1 + s d) e^(-s d) / d^3 r dr = 2 pi z [e^(-s z) / z - e^(-s D) / D],
    // D = sqrt(R^2 + z^2), for each pole.
    const float r2 = std::max(radius, 0.0f) * std::max(radius, 0.0f);
    RGB out;
    for (int c = 0; c < 3; ++c) {
        const float s = sigmaTr_[c];
        auto pole = [&](float z) {
            const float d = std::sqrt(r2 + z * z);
            return std::exp(-s * z) - z * std::exp(-s * d) / d;
        };
        out[c] = 0.5f * alphaPrime_[c] * (pole(zr_[c]) + pole(zv_[c]));
    }
    return out;
}

RGB DipoleProfile::fractionWithin(float radius) const {
    const RGB total = totalReflectance(), within = reflectanceWithin(radius);
    RGB out;
    for (int c = 0; c < 3; ++c)
        out[c] = total[c] > 0 ? std::clamp(within[c] / total[c], 0.0f, 1.0f) : 1.0f;
    return out;
}

RGB dipoleAlbedoForReflectance(const RGB& reflectance, float eta) {
    const float A = boundaryTerm(eta);
    RGB out;
    for (int c = 0; c < 3; ++c) {
        const float target = std::isfinite(reflectance[c]) ? reflectance[c] : 0.0f;
        float lo = 0, hi = 1;
        for (int it = 0; it < 24; ++it) {
            const float mid = 0.5f * (lo + hi);
            (totalReflectanceOf(mid, A) < target ? lo : hi) = mid;
        }
        out[c] = 0.5f * (lo + hi);
    }
    return out;
}

IrradianceTree::IrradianceTree(std::vector<IrradianceSample> samples, int leafSize)
    : samples_(std::move(samples)), leafSize_(std::max(1, leafSize)) {
    // Non-finite samples carry no light.
    samples_.erase(std::remove_if(samples_.begin(), samples_.end(),
                                  [](const IrradianceSample& s) {
                                      return !isFinite(s.p) || !isFinite(s.irradiance) ||
                                             !(s.area >= 0) || !std::isfinite(s.area);
                                  }),
                   samples_.end());
    if (!samples_.empty()) build(0, int(samples_.size()), 0);
}

int IrradianceTree::build(int first, int count, int depth) {
    const int index = int(nodes_.size());
    nodes_.emplace_back();
    Node n;
    n.bmin = Vec3(kInfinity);
    n.bmax = Vec3(-kInfinity);
    glm::dvec3 weighted(0), normal(0);
    double weight = 0;
    for (int i = first; i < first + count; ++i) {
        const IrradianceSample& s = samples_[i];
        n.bmin = glm::min(n.bmin, s.p);
        n.bmax = glm::max(n.bmax, s.p);
        n.area += s.area;
        n.power += glm::dvec3(s.irradiance) * double(s.area);
        normal += glm::dvec3(s.n) * double(s.area);
        const double w = double(s.area) * (double(luminance(s.irradiance)) + 1e-12);
        weighted += glm::dvec3(s.p) * w;
        weight += w;
    }
    const Vec3 mean = Vec3(weighted / weight);
    n.centroid =
        weight > 0 && isFinite(mean) ? glm::clamp(mean, n.bmin, n.bmax) : 0.5f * (n.bmin + n.bmax);
    const Vec3 meanNormal(n.area > 0 ? normal / n.area : glm::dvec3(0));
    n.normal = isFinite(meanNormal) ? meanNormal : Vec3(0);
    n.first = first;
    n.count = count;
    for (int& c : n.child)
        c = -1;
    const Vec3 extent = n.bmax - n.bmin;
    if (count > leafSize_ && depth < 32 && maxComponent(extent) > 0) {
        n.leaf = false;
        const Vec3 mid = 0.5f * (n.bmin + n.bmax);
        auto octant = [&](const Vec3& p) {
            return (p.x > mid.x ? 1 : 0) | (p.y > mid.y ? 2 : 0) | (p.z > mid.z ? 4 : 0);
        };
        std::sort(samples_.begin() + first, samples_.begin() + first + count,
                  [&](const IrradianceSample& a, const IrradianceSample& b) {
                      return octant(a.p) < octant(b.p);
                  });
        int start = first;
        for (int o = 0; o < 8; ++o) {
            int end = start;
            while (end < first + count && octant(samples_[end].p) == o)
                ++end;
            if (end > start) {
                const int child = build(start, end - start, depth + 1);
                n.child[o] = child;
            }
            start = end;
        }
    }
    nodes_[index] = n;
    return index;
}

namespace {
// A sum of finite non-negative terms may still exceed float: it is kept at float's largest.
RGB toFiniteRGB(const glm::dvec3& v) {
    return RGB(glm::clamp(v, glm::dvec3(0), glm::dvec3(std::numeric_limits<float>::max())));
}
} // namespace

RGB IrradianceTree::bruteForce(const Vec3& x, const DipoleProfile& profile) const {
    glm::dvec3 sum(0);
    for (const IrradianceSample& s : samples_)
        sum += glm::dvec3(profile.rd(glm::length(x - s.p))) * glm::dvec3(s.irradiance) *
               double(s.area);
    return toFiniteRGB(sum);
}

template <class F> int IrradianceTree::visit(const Vec3& x, float maxSolidAngle, F&& f) const {
    if (nodes_.empty()) return 0;
    int stack[512];
    int top = 0, count = 0;
    stack[top++] = 0;
    while (top > 0) {
        const Node& n = nodes_[stack[--top]];
        ++count;
        const bool inside =
            glm::all(glm::greaterThanEqual(x, n.bmin)) && glm::all(glm::lessThanEqual(x, n.bmax));
        const double d2 = glm::dot(glm::dvec3(x - n.centroid), glm::dvec3(x - n.centroid));
        if (!inside && d2 > 0 && n.area / d2 < maxSolidAngle) {
            f(n.centroid, n.normal, n.area, n.power, true); // the cluster as one sample
            continue;
        }
        if (n.leaf) {
            for (int i = n.first; i < n.first + n.count; ++i) {
                const IrradianceSample& s = samples_[i];
                f(s.p, s.n, double(s.area), glm::dvec3(s.irradiance) * double(s.area), false);
            }
            continue;
        }
        for (int c : n.child)
            if (c >= 0 && top < 512) stack[top++] = c;
    }
    return count;
}

RGB IrradianceTree::radiantExitance(const Vec3& x, const DipoleProfile& profile,
                                    float maxSolidAngle, int* visited) const {
    glm::dvec3 sum(0);
    const int count = visit(x, maxSolidAngle,
                            [&](const Vec3& p, const Vec3&, double, const glm::dvec3& power, bool) {
                                sum += glm::dvec3(profile.rd(glm::length(x - p))) * power;
                            });
    if (visited) *visited = count;
    return toFiniteRGB(sum);
}

IrradianceTree::FarLight IrradianceTree::farIrradiance(const Vec3& x, const Vec3& n,
                                                       const RadialProfile& profile,
                                                       float nearRadius,
                                                       float maxSolidAngle) const {
    glm::dvec3 farPower(0), farWeight(0), allPower(0), allWeight(0), through(0), throughWeight(0);
    const float near2 = nearRadius * nearRadius, nearNormal = 0.25f * nearRadius;
    visit(x, maxSolidAngle,
          [&](const Vec3& p, const Vec3& pn, double area, const glm::dvec3& power, bool cluster) {
              const Vec3 d = p - x;
              const float r = glm::length(d);
              const glm::dvec3 k(profile.rd(r));
              allPower += k * power;
              allWeight += k * area;
              // The far side of a thin part lies behind x's tangent plane, facing the other way
              // (a cluster, whose normals differ, a quarter radius behind). Across a groove (in
              // front, facing x) or on the walls of a crease it is near within the radius.
              // Elsewhere a sample counts by how much it faces x's side: the light below a fold
              // reaches x around the fold, not across it.
              // A normal not known (or a cluster's, whose normals cancel) counts as facing x.
              const float length = glm::length(pn);
              const bool known = length > 0.1f;
              const float behind = -glm::dot(d, n), facing = known ? glm::dot(pn, n) / length : 1;
              const bool otherSide =
                  behind > (cluster || !known ? nearNormal : 0.0f) && (!known || facing <= 0);
              if (otherSide) {
                  // Not nearer than the sample's own extent: its light enters over its area,
                  // not at one point (the density grows as 1 / r towards a thin part's face).
                  const float spread = 0.5f * float(std::sqrt(area));
                  const glm::dvec3 t(profile.transmissionDensity(std::max(r, spread)));
                  through += t * power;
                  throughWeight += t * area;
                  return;
              }
              if (glm::dot(d, d) <= near2) return;
              const double agree = double(std::max(facing, 0.0f));
              farPower += agree * k * power;
              farWeight += agree * k * area;
          });
    glm::dvec3 out(0);
    for (int c = 0; c < 3; ++c)
        out[c] = farWeight[c] > 0   ? farPower[c] / farWeight[c]
                 : allWeight[c] > 0 ? allPower[c] / allWeight[c]
                                    : 0.0;
    FarLight light;
    light.beyond = toFiniteRGB(out);
    light.transmitted = toFiniteRGB(through);
    light.throughWeight = toFiniteRGB(throughWeight);
    return light;
}

} // namespace dermis
