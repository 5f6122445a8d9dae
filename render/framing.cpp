#include "framing.h"

#include "core/log.h"

#include <glm/gtc/matrix_transform.hpp>

namespace dermis {

Mat4 lookAt(const Vec3& eye, const Vec3& target, const Vec3& up) {
    // glm::lookAt gives world-to-camera; the camera description wants its inverse.
    return glm::inverse(glm::lookAt(eye, target, up));
}

CameraDesc frameBounds(const Vec3& bmin, const Vec3& bmax, float fov, float aspect) {
    CameraDesc c;
    c.verticalFovDegrees = fov;
    const Vec3 center = 0.5f * (bmin + bmax);
    const float radius = std::max(0.5f * glm::length(bmax - bmin), 1e-6f);
    const float half = 0.5f * fov * kPi / 180.0f;
    const float fit = std::min(half, std::atan(std::tan(half) * aspect));
    const float dist = radius / std::sin(fit) * 1.05f;
    const Vec3 dir = glm::normalize(Vec3(0, 0.15f, 1));
    c.cameraToWorld = lookAt(center + dir * dist, center, Vec3(0, 1, 0));
    c.nearClip = dist * 1e-4f;
    c.farClip = dist * 1e4f;
    c.focusDistance = dist;
    return c;
}

void ensureLight(SceneDesc& scene) {
    if (!scene.lights.empty()) return;
    logInfo("the scene has no light: adding a constant white dome");
    LightDesc dome;
    dome.name = "default dome";
    dome.type = LightType::Dome;
    dome.intensity = 1;
    scene.lights.push_back(dome);
}

} // namespace dermis
