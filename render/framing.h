// Defaults for scenes that lack a camera or lights.
#pragma once

#include "scene.h"

namespace dermis {

// A camera looking at the bounds' centre from +z (slightly above), framing them.
CameraDesc frameBounds(const Vec3& bmin, const Vec3& bmax, float verticalFovDegrees, float aspect);
// A camera looking from `eye` at `target` with +y up.
Mat4 lookAt(const Vec3& eye, const Vec3& target, const Vec3& up);
// Adds a constant white dome when a scene has no light (and says so).
void ensureLight(SceneDesc& scene);

} // namespace dermis
