#include "camera.h"

#include "core/log.h"

namespace dermis {

Camera::Camera(const CameraDesc& d, int width, int height) : width_(width), height_(height) {
    toWorld_ = d.cameraToWorld;
    valid_ = isFinite(toWorld_) && isAffine(toWorld_) && width > 0 && height > 0;
    if (!isFinite(toWorld_) || !isAffine(toWorld_)) {
        logWarning("camera: non-finite or projective transform; using the identity");
        toWorld_ = Mat4(1);
        valid_ = width > 0 && height > 0;
    }
    float fov = d.verticalFovDegrees;
    if (!(fov > 0.01f && fov < 179.0f)) {
        logWarning("camera: field of view " + std::to_string(fov) +
                   " degrees is out of range; using 40");
        fov = 40;
    }
    tanHalf_ = std::tan(0.5f * fov * kPi / 180.0f);
    const float aspect = float(width) / float(std::max(height, 1));
    if (d.useScreenWindow) {
        screenMin_ = d.screenMin;
        screenMax_ = d.screenMax;
    } else {
        screenMin_ = Vec2(-aspect, -1);
        screenMax_ = Vec2(aspect, 1);
    }
    ortho_ = d.orthographic;
    near_ = std::max(0.0f, std::isfinite(d.nearClip) ? d.nearClip : 0.0f);
    far_ = d.farClip > near_ ? d.farClip : kInfinity;
    if (d.fStop > 0 && d.focalLength > 0 && d.focusDistance > 0) {
        lensRadius_ = 0.5f * d.focalLength / d.fStop;
        focus_ = d.focusDistance;
    }
    spread_ =
        std::atan(2 * tanHalf_ * (screenMax_.y - screenMin_.y) * 0.5f / float(std::max(height, 1)));
}

float Camera::pixelSizeAt(float distance) const {
    const float screen = (screenMax_.y - screenMin_.y) / float(std::max(height_, 1));
    // World units per camera unit (a camera transform may scale).
    const float scale = glm::length(Vec3(toWorld_[1]));
    return ortho_ ? screen * scale : screen * tanHalf_ * distance;
}

Ray Camera::generateRay(float px, float py, Vec2 uLens) const {
    const float sx = screenMin_.x + (screenMax_.x - screenMin_.x) * (px / width_);
    const float sy = screenMax_.y - (screenMax_.y - screenMin_.y) * (py / height_);
    Ray r;
    Vec3 o(0), d;
    if (ortho_) {
        o = Vec3(sx, sy, 0);
        d = Vec3(0, 0, -1);
    } else {
        d = glm::normalize(Vec3(sx * tanHalf_, sy * tanHalf_, -1));
        if (lensRadius_ > 0) {
            const Vec2 lens = sampleConcentricDisk(uLens) * lensRadius_;
            const float ft = focus_ / -d.z;
            const Vec3 pFocus = d * ft;
            o = Vec3(lens.x, lens.y, 0);
            d = glm::normalize(pFocus - o);
        }
    }
    // Clipping planes are distances along -z in camera space.
    const float cosZ = std::max(-d.z, 1e-6f);
    r.tMin = near_ / cosZ;
    r.tMax = std::isfinite(far_) ? far_ / cosZ : kInfinity;
    const Vec3 ow = Vec3(toWorld_ * Vec4(o, 1));
    const Vec3 dw = Mat3(toWorld_) * d;
    const float len = glm::length(dw);
    r.o = ow;
    r.d = len > 0 ? dw / len : dw;
    r.tMin *= len;
    r.tMax *= len;
    return r;
}

} // namespace dermis
