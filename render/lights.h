// Light sources: dome (lat-long image, importance-sampled; constant colour
// without one), distant (with an angular size), sphere, rect, disk and
// cylinder. All quantities are radiance in the rendering space.
#pragma once

#include "core/image.h"
#include "core/sampling.h"
#include "scene.h"

#include <vector>

namespace dermis {

// The dome's lat-long convention (UsdLux): +Y is the pole, the image centre
// looks down -Z; uv in [0,1]^2 with v = 0 at the top row.
Vec2 dirToLatLong(const Vec3& d);
Vec3 latLongToDir(Vec2 uv);

struct LightSample {
    Vec3 wi;        // towards the light
    float distance; // to the sampled point (kInfinity for dome and distant)
    RGB radiance;   // arriving along -wi
    float pdf;      // solid angle, including the light selection probability
    bool delta = false;
    int light = -1; // which light of the set
};

class Light {
  public:
    // Converts a description; returns false (with a message) for lights that
    // cannot emit (non-finite transform, zero size, no energy).
    bool init(const LightDesc& desc, std::string* why);

    bool sample(const Vec3& p, Vec2 u, LightSample* out) const;
    // Radiance and solid-angle pdf of a direction that escaped the scene (dome,
    // distant with a size).
    RGB evalEnvironment(const Vec3& dir, float* pdf) const;
    // Intersection of a ray with an area light's shape: distance, radiance and
    // solid-angle pdf of having sampled that point from `o`.
    bool intersect(const Vec3& o, const Vec3& d, float tMax, float* t, RGB* radiance,
                   float* pdf) const;
    bool isEnvironment() const { return type_ == LightType::Dome || type_ == LightType::Distant; }
    bool isDelta() const { return delta_; }
    LightType type() const { return type_; }
    bool visibleToCamera() const { return visibleToCamera_; }
    // Light linking: whether it lights a surface in the groups `receiverGroups`, and the ray
    // mask of its shadow rays (World::build gives every geometry bit 0 and bit k + 1 for each
    // group k it is in).
    bool illuminates(uint32_t receiverGroups) const {
        return lightGroup_ < 0 || ((receiverGroups >> lightGroup_) & 1u);
    }
    uint32_t shadowRayMask() const { return shadowGroup_ < 0 ? 1u : 1u << (shadowGroup_ + 1); }
    float power() const { return power_; }

  private:
    RGB domeRadiance(const Vec3& dirWorld) const;
    float domePdf(const Vec3& dirWorld) const;

    LightType type_ = LightType::Distant;
    Mat4 xf_{1}, inv_{1};
    RGB radiance_{0};
    bool delta_ = false;
    bool visibleToCamera_ = true;
    int lightGroup_ = -1, shadowGroup_ = -1;
    float power_ = 0;
    // distant
    Vec3 dir_{0, 0, 1}; // towards the light
    float cosMax_ = 1;
    // shapes (world space)
    Vec3 center_{0}, axisX_{1, 0, 0}, axisY_{0, 1, 0}, normal_{0, 0, -1};
    float radius_ = 0, halfW_ = 0, halfH_ = 0, halfLen_ = 0, area_ = 0;
    // dome
    Image env_;
    Distribution2D envDist_;
};

class LightSet {
  public:
    void build(const std::vector<LightDesc>& descs);
    bool empty() const { return lights_.empty(); }
    size_t size() const { return lights_.size(); }
    const Light& operator[](size_t i) const { return lights_[i]; }
    // Picks a light (by power) and samples it.
    bool sample(const Vec3& p, float uLight, Vec2 u, LightSample* out) const;
    float selectionProbability(size_t i) const { return prob_[i]; }

  private:
    std::vector<Light> lights_;
    std::vector<float> prob_, cdf_;
};

} // namespace dermis
