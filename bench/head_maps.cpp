#include "head_maps.h"

#include "core/rng.h"
#include "preprocess/normalmap.h"
#include "preprocess/profile.h"

#include <filesystem>

namespace dermis::bench {

std::string attachHeadMaps(SceneDesc& scene, const std::string& dir, int n, float texelMm) {
    std::filesystem::create_directories(dir);
    Image spec(n, n, 3);
    Rng rng(17, 3);
    std::vector<Vec3> pores(size_t(n) * n / 60);
    for (Vec3& p : pores)
        p = Vec3(rng.next() * n, rng.next() * n, 1.0f + 1.5f * rng.next());
    std::vector<float> h(size_t(n) * n, 0.0f);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
            h[size_t(y) * n + x] =
                -0.3f * std::pow(std::abs(std::sin((x + 0.4f * y) * 0.21f)), 6.0f);
    for (const Vec3& p : pores) {
        const int r = int(std::ceil(3 * p.z));
        for (int y = int(p.y) - r; y <= int(p.y) + r; ++y)
            for (int x = int(p.x) - r; x <= int(p.x) + r; ++x) {
                if (x < 0 || y < 0 || x >= n || y >= n) continue;
                const float d2 = sqr(x - p.x) + sqr(y - p.y);
                h[size_t(y) * n + x] -= 0.8f * std::exp(-d2 / (2 * p.z * p.z));
            }
    }
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            auto at = [&](int xx, int yy) {
                return h[size_t(std::clamp(yy, 0, n - 1)) * n + std::clamp(xx, 0, n - 1)];
            };
            const float dx = 0.5f * (at(x + 1, y) - at(x - 1, y)),
                        dy = 0.5f * (at(x, y + 1) - at(x, y - 1));
            spec.setRgb(x, y, glm::normalize(Vec3(-dx, -dy, 1)));
        }
    ChannelNormals ch;
    std::vector<std::string> errors;
    if (!convolveWithProfile(spec, nullptr, texelMm, skinProfile(), ch, errors))
        return errors.empty() ? "profile convolution failed" : errors[0];
    const std::string names[4] = {"spec.exr", "r.exr", "g.exr", "b.exr"};
    for (int i = 0; i < 4; ++i) {
        const std::string err =
            writeNormalMap(dir + "/" + names[i], i == 0 ? spec : ch.normal[i - 1], false);
        if (!err.empty()) return err;
    }
    int first = int(scene.textures.size());
    for (int i = 0; i < 4; ++i) {
        TextureRef r;
        r.path = dir + "/" + names[i];
        r.colorSpace = "raw";
        r.flipV = false; // glTF uv convention
        r.fallback = Vec4(0, 0, 1, 1);
        scene.textures.push_back(r);
    }
    MaterialDesc skin = MaterialDesc::defaultSkin();
    skin.specularNormal.texture = first;
    for (int k = 0; k < 3; ++k)
        skin.diffuseNormal[k].texture = first + 1 + k;
    scene.materials.push_back(skin);
    for (MeshDesc& m : scene.meshes)
        m.material = int(scene.materials.size() - 1);
    for (InstanceDesc& i : scene.instances)
        i.material = -1;
    return {};
}

} // namespace dermis::bench
