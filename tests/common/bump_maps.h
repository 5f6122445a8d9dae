// Procedural bump normal maps for tests: a tangent-space specular normal map of
// round bumps and the three per-channel diffuse maps made from it by the
// preprocessor's profile-convolution route (red smoothest).
#pragma once

#include "core/image.h"
#include "preprocess/normalmap.h"
#include "preprocess/profile.h"
#include "render/scene.h"

#include <string>

namespace dermis::test {

struct BumpMapPaths {
    std::string specular, channel[3];
};

inline BumpMapPaths writeBumpMaps(const std::string& dir, int n = 128, float texelMm = 0.08f) {
    Image spec(n, n, 3);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            // A lattice of Gaussian bumps, 12 texels apart.
            const float fx = float(x % 12) - 5.5f, fy = float(y % 12) - 5.5f;
            const float g = std::exp(-(fx * fx + fy * fy) / 8.0f);
            const Vec3 grad = -Vec3(fx, fy, 0) * (g / 4.0f) * 0.8f;
            spec.setRgb(x, y, glm::normalize(Vec3(-grad.x, -grad.y, 1)));
        }
    ChannelNormals ch;
    std::vector<std::string> errors;
    convolveWithProfile(spec, nullptr, texelMm, skinProfile(), ch, errors);
    BumpMapPaths p;
    p.specular = dir + "/bump_spec.exr";
    writeNormalMap(p.specular, spec, false);
    const char* names[3] = {"/bump_r.exr", "/bump_g.exr", "/bump_b.exr"};
    for (int k = 0; k < 3; ++k) {
        p.channel[k] = dir + names[k];
        writeNormalMap(p.channel[k], ch.normal[k], false);
    }
    return p;
}

// Texture entry for a float normal map that stores unit vectors directly.
inline int addNormalTexture(SceneDesc& s, const std::string& path) {
    TextureRef r;
    r.path = path;
    r.colorSpace = "raw";
    r.fallback = Vec4(0, 0, 1, 1);
    s.textures.push_back(r);
    return int(s.textures.size() - 1);
}

} // namespace dermis::test
