// Perspective (optionally thin-lens) and orthographic cameras.
#pragma once

#include "scene.h"
#include "world.h"

namespace dermis {

class Camera {
  public:
    Camera() = default;
    Camera(const CameraDesc& desc, int width, int height);
    // Ray through film position (px, py) in pixels (top-left origin); uLens for depth of field.
    Ray generateRay(float px, float py, Vec2 uLens) const;
    // Angle subtended by one pixel, for texture footprints (ray cones).
    float pixelSpreadAngle() const { return spread_; }
    // The height of a pixel, in world units, on a plane facing the camera `distance` away (any
    // distance for an orthographic camera): how far apart on screen two points that far are.
    float pixelSizeAt(float distance) const;
    Vec3 position() const { return Vec3(toWorld_[3]); }
    bool valid() const { return valid_; }
    // Unit viewing direction (camera -z) in world space, for eye-space depth.
    Vec3 forward() const { return safeNormalize(-Vec3(toWorld_[2]), Vec3(0, 0, -1)); }

  private:
    Mat4 toWorld_{1};
    Vec2 screenMin_{-1, -1}, screenMax_{1, 1};
    int width_ = 1, height_ = 1;
    float tanHalf_ = 0.36f, lensRadius_ = 0, focus_ = 1, near_ = 0, far_ = kInfinity,
          spread_ = 1e-3f;
    bool ortho_ = false, valid_ = false;
};

} // namespace dermis
