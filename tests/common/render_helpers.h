// Shared test helpers: build a scene, render it, read pixels.
#pragma once

#include "render/framing.h"
#include "render/primitives.h"
#include "render/renderer.h"

#include <glm/gtc/matrix_transform.hpp>

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>

namespace dermis::test {

struct Rendered {
    std::unique_ptr<World> world;
    std::unique_ptr<Renderer> renderer;
    Image color() const { return renderer->film().resolve(Aov::Color); }
};

// Every render through this helper also asserts that no sample was NaN, infinite or negative:
// the film hides such samples (dropped or clamped), so a test that checked only that the
// film is finite could not fail on them.
inline Rendered render(const SceneDesc& scene, const CameraDesc& cam, RenderSettings s) {
    Rendered r;
    r.world = std::make_unique<World>();
    std::string err;
    EXPECT_TRUE(r.world->build(scene, WorldOptions(), &err)) << err;
    r.renderer = std::make_unique<Renderer>(*r.world, Camera(cam, s.width, s.height), s);
    r.renderer->renderAll([](int, int) {});
    EXPECT_EQ(r.renderer->counters().nonFiniteSamples, 0u) << "NaN or infinite samples";
    EXPECT_EQ(r.renderer->counters().negativeSamples, 0u) << "negative samples";
    return r;
}

// A small render of a medium in one mode: size x size pixels, deep paths (light in a medium
// bounces often).
inline RenderSettings mediumSettings(ShadingMode mode, int spp, uint64_t seed = 0, int size = 4) {
    RenderSettings rs;
    rs.width = rs.height = size;
    rs.samplesPerPixel = spp;
    rs.maxDepth = 16;
    rs.seed = seed;
    rs.shading.mode = mode;
    return rs;
}

// The mean of an image's pixels.
inline RGB meanPixel(const Image& img) {
    RGB mean(0);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            mean += img.rgb(x, y) / float(img.width * img.height);
    return mean;
}

inline CameraDesc lookAtCamera(const Vec3& eye, const Vec3& target, float fov = 30) {
    CameraDesc c;
    c.cameraToWorld =
        lookAt(eye, target,
               std::abs(glm::normalize(target - eye).y) > 0.99f ? Vec3(0, 0, 1) : Vec3(0, 1, 0));
    c.verticalFovDegrees = fov;
    c.nearClip = 0;
    return c;
}

// A distant light shining from `towards` (its -z axis points the other way).
inline LightDesc distantLight(const Vec3& towards, float intensity, float angleDegrees = 0) {
    LightDesc l;
    l.type = LightType::Distant;
    l.angleDegrees = angleDegrees;
    l.intensity = intensity;
    const Vec3 z = glm::normalize(towards);
    const Frame f(z);
    l.transform = Mat4(Vec4(f.t, 0), Vec4(f.b, 0), Vec4(z, 0), Vec4(0, 0, 0, 1));
    return l;
}

inline int addMaterial(SceneDesc& s, const MaterialDesc& m) {
    s.materials.push_back(m);
    return int(s.materials.size() - 1);
}

inline void addMesh(SceneDesc& s, MeshDesc m, const Mat4& xf = Mat4(1), int material = -1,
                    uint32_t primId = 0) {
    m.material = material;
    s.meshes.push_back(std::move(m));
    InstanceDesc inst;
    inst.mesh = int(s.meshes.size() - 1);
    inst.transform = xf;
    inst.primId = primId;
    s.instances.push_back(inst);
}

// A constant white dome of radiance 1 (irradiance pi on an open plane), unseen by the camera.
inline LightDesc uniformDome() {
    LightDesc dome;
    dome.type = LightType::Dome;
    dome.visibleToCamera = false;
    return dome;
}

inline MaterialDesc lambert(RGB albedo) {
    MaterialDesc m;
    m.type = MaterialType::Skin; // skin with no specular: a pure Lambertian
    m.diffuseColor.value = albedo;
    m.specularIntensity.value = 0;
    return m;
}

inline std::string tempDir(const std::string& name) {
    const auto p = std::filesystem::temp_directory_path() /
                   ("dermis-test-" + name + "-" + std::to_string(::getpid()));
    std::filesystem::create_directories(p);
    return p.string();
}

inline bool allFinite(const Image& img) {
    for (float v : img.pixels)
        if (!std::isfinite(v)) return false;
    return true;
}

inline std::string sharedDir() {
    return DERMIS_SHARED_DIR;
}
inline std::string sourceDir() {
    return DERMIS_SOURCE_DIR;
}

} // namespace dermis::test
