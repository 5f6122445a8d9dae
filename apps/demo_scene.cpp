#include "demo_scene.h"

#include "core/image.h"
#include "core/rng.h"
#include "preprocess/asset.h"
#include "preprocess/normalmap.h"
#include "preprocess/profile.h"
#include "render/gltf_loader.h"

#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>

namespace dermis {

namespace fs = std::filesystem;

namespace {

// Height field in mm over the patch: wrinkles (anisotropic furrows with a
// wandering direction) and pores (small Gaussian pits scattered at random).
struct SkinRelief {
    struct Pore {
        Vec2 c;
        float r, depth;
    };
    std::vector<Pore> pores;
    float size;

    SkinRelief(float patchMm, unsigned seed) : size(patchMm) {
        Rng rng(seed, 1);
        const int count = int(patchMm * patchMm * 1.2f); // about 1.2 pores per mm^2
        for (int i = 0; i < count; ++i)
            pores.push_back({Vec2(rng.next() * patchMm, rng.next() * patchMm),
                             0.06f + 0.06f * rng.next(), 0.03f + 0.03f * rng.next()});
    }

    float height(float x, float y) const {
        float h = 0;
        // Two families of crossing furrows, as in the skin's micro-relief.
        const float a = 0.35f * std::sin(0.21f * x + 0.13f * y);
        for (int k = 0; k < 2; ++k) {
            const float ang = (k == 0 ? 0.5f : -0.7f) + a;
            const float u = x * std::cos(ang) + y * std::sin(ang);
            const float s = std::sin(u * kTwoPi / (k == 0 ? 0.9f : 1.4f));
            h -= (k == 0 ? 0.025f : 0.015f) * std::pow(std::abs(s), 8.0f);
        }
        // One deeper wrinkle across the patch.
        const float d = y - 0.55f * size - 0.08f * size * std::sin(x * 0.25f);
        h -= 0.12f * std::exp(-d * d / (2 * 0.12f * 0.12f));
        for (const Pore& p : pores) {
            const Vec2 q = Vec2(x, y) - p.c;
            const float r2 = glm::dot(q, q);
            if (r2 < 9 * p.r * p.r) h -= p.depth * std::exp(-r2 / (2 * p.r * p.r));
        }
        return h;
    }
};

// Low-frequency shape of the patch (cm): a gentle cheek-like dome.
float bulgeCm(float x, float y) {
    return -0.06f * (x * x + 0.6f * y * y);
}

std::string writeSky(const std::string& path) {
    const int w = 256, h = 128;
    Image sky(w, h, 3);
    const Vec3 sunDir = glm::normalize(Vec3(-0.6f, 0.35f, -0.2f));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float phi = ((x + 0.5f) / w - 0.5f) * kTwoPi, theta = (y + 0.5f) / h * kPi;
            const Vec3 d(std::sin(theta) * std::sin(phi), std::cos(theta),
                         -std::sin(theta) * std::cos(phi));
            RGB c;
            if (d.y >= 0) {
                const float t = std::pow(1 - d.y, 3.0f);
                c = glm::mix(RGB(0.25f, 0.45f, 0.95f), RGB(0.95f, 0.9f, 0.85f), t);
            } else {
                c = RGB(0.18f, 0.15f, 0.12f) * (1 + d.y * 0.5f); // warm ground bounce
            }
            const float cs = glm::dot(d, sunDir);
            c += RGB(1.0f, 0.8f, 0.6f) * 2.0f * std::pow(std::max(cs, 0.0f), 64.0f);
            sky.setRgb(x, y, c);
        }
    return writeImageAtomic(path, sky, 32);
}

} // namespace

std::string generateDemoScene(const std::string& directory, DemoScene* out, const DemoOptions& o) {
    std::error_code ec;
    fs::create_directories(directory, ec);
    if (ec) return "demo: cannot create '" + directory + "': " + ec.message();
    const int n = o.textureSize;
    const float texelMm = o.patchMm / n;
    const SkinRelief relief(o.patchMm, o.seed);

    // Height field and its normals (tangent space: T = +u = +x, B = +v, image rows go down in y).
    std::vector<float> hgt(size_t(n) * n);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
            hgt[size_t(y) * n + x] = relief.height((x + 0.5f) * texelMm, (y + 0.5f) * texelMm);
    Image specN(n, n, 3), albedo(n, n, 3);
    Rng rng(o.seed, 2);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            auto hAt = [&](int xx, int yy) {
                return hgt[size_t(std::clamp(yy, 0, n - 1)) * n + std::clamp(xx, 0, n - 1)];
            };
            const float dx = (hAt(x + 1, y) - hAt(x - 1, y)) / (2 * texelMm);
            const float dy = (hAt(x, y + 1) - hAt(x, y - 1)) / (2 * texelMm);
            // Image y grows with v; the tangent frame's bitangent is +v.
            specN.setRgb(x, y, glm::normalize(Vec3(-dx, -dy, 1)));
            const float cavity = std::clamp(-hAt(x, y) * 6.0f, 0.0f, 1.0f);
            const float mottling =
                0.03f * std::sin(x * 0.05f) * std::sin(y * 0.037f) + 0.02f * (rng.next() - 0.5f);
            RGB a = RGB(0.62f, 0.40f, 0.31f) * (1 + mottling);
            a = glm::mix(a, RGB(0.55f, 0.30f, 0.25f), 0.5f * cavity);
            albedo.setRgb(x, y, a);
        }
    ChannelNormals channels;
    std::vector<std::string> errors;
    if (!convolveWithProfile(specN, nullptr, texelMm, skinProfile(), channels, errors))
        return "demo: normal synthesis failed: " + (errors.empty() ? std::string("?") : errors[0]);

    const fs::path dir(directory);
    const char* names[3] = {"diffuse_normal_r.png", "diffuse_normal_g.png", "diffuse_normal_b.png"};
    std::string err;
    for (int k = 0; k < 3 && err.empty(); ++k)
        err = writeNormalMap((dir / names[k]).string(), channels.normal[k], true);
    if (err.empty()) err = writeNormalMap((dir / "specular_normal.png").string(), specN, true);
    if (err.empty()) err = writeColorMap((dir / "albedo.png").string(), albedo, true);
    if (err.empty()) err = writeSky((dir / "sky.exr").string());
    if (!err.empty()) return "demo: " + err;

    // The mesh: a grid over the patch, in cm, with the dome's curvature.
    const int g = 64;
    const float sizeCm = o.patchMm / 10;
    std::vector<float> pos, nrm, uv;
    std::vector<uint32_t> idx;
    for (int j = 0; j <= g; ++j)
        for (int i = 0; i <= g; ++i) {
            const float u = float(i) / g, v = float(j) / g;
            const float x = (u - 0.5f) * sizeCm, y = (0.5f - v) * sizeCm;
            const float z = bulgeCm(x, y);
            const Vec3 nn = glm::normalize(Vec3(0.12f * x, 0.072f * y, 1));
            pos.insert(pos.end(), {x, y, z});
            nrm.insert(nrm.end(), {nn.x, nn.y, nn.z});
            uv.insert(uv.end(), {u, v});
        }
    for (int j = 0; j < g; ++j)
        for (int i = 0; i < g; ++i) {
            const uint32_t a = j * (g + 1) + i, b = a + 1, c = a + g + 1, d = c + 1;
            idx.insert(idx.end(), {a, c, b, b, c, d});
        }
    std::vector<unsigned char> bin;
    auto append = [&](const void* p, size_t bytes) {
        const size_t off = bin.size();
        bin.resize(off + bytes);
        std::memcpy(bin.data() + off, p, bytes);
        return off;
    };
    const size_t oPos = append(pos.data(), pos.size() * 4),
                 oNrm = append(nrm.data(), nrm.size() * 4), oUv = append(uv.data(), uv.size() * 4),
                 oIdx = append(idx.data(), idx.size() * 4);
    {
        std::ofstream f(dir / "skin_patch.bin", std::ios::binary);
        f.write(reinterpret_cast<const char*>(bin.data()), std::streamsize(bin.size()));
        if (!f) return "demo: cannot write " + (dir / "skin_patch.bin").string();
    }
    using nlohmann::json;
    const size_t nv = pos.size() / 3;
    float zmin = 1e9f, zmax = -1e9f;
    for (size_t i = 0; i < nv; ++i) {
        zmin = std::min(zmin, pos[3 * i + 2]);
        zmax = std::max(zmax, pos[3 * i + 2]);
    }
    json j;
    j["asset"] = {{"version", "2.0"}, {"generator", "dermis demo"}};
    j["extensionsUsed"] = {"DERMIS_materials_skin", "KHR_lights_punctual"};
    j["buffers"] = {{{"uri", "skin_patch.bin"}, {"byteLength", bin.size()}}};
    j["bufferViews"] = {{{"buffer", 0}, {"byteOffset", oPos}, {"byteLength", pos.size() * 4}},
                        {{"buffer", 0}, {"byteOffset", oNrm}, {"byteLength", nrm.size() * 4}},
                        {{"buffer", 0}, {"byteOffset", oUv}, {"byteLength", uv.size() * 4}},
                        {{"buffer", 0}, {"byteOffset", oIdx}, {"byteLength", idx.size() * 4}}};
    j["accessors"] = {
        {{"bufferView", 0},
         {"componentType", 5126},
         {"count", nv},
         {"type", "VEC3"},
         {"min", {-sizeCm / 2, -sizeCm / 2, zmin}},
         {"max", {sizeCm / 2, sizeCm / 2, zmax}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", nv}, {"type", "VEC3"}},
        {{"bufferView", 2}, {"componentType", 5126}, {"count", nv}, {"type", "VEC2"}},
        {{"bufferView", 3}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}}};
    j["images"] = {{{"uri", "albedo.png"}},
                   {{"uri", "specular_normal.png"}},
                   {{"uri", names[0]}},
                   {{"uri", names[1]}},
                   {{"uri", names[2]}}};
    j["textures"] = {
        {{"source", 0}}, {{"source", 1}}, {{"source", 2}}, {{"source", 3}}, {{"source", 4}}};
    json skin;
    skin["diffuseNormalTextures"] = json::array({{{"index", 2}}, {{"index", 3}}, {{"index", 4}}});
    skin["specularNormalTexture"] = {{"index", 1}};
    // A slightly oily skin (rho_s 0.4, m 0.22 rather than the 0.18, 0.3 defaults) so that
    // the highlight, which carries the pores in every mode, is visible at a glance.
    skin["specularIntensity"] = 0.4;
    skin["roughness"] = 0.22;
    skin["ior"] = 1.4;
    skin["scattering"] = {{"unitsPerMm", 0.1}};
    json material;
    material["name"] = "skin";
    material["pbrMetallicRoughness"] = {
        {"baseColorTexture", {{"index", 0}}}, {"metallicFactor", 0.0}, {"roughnessFactor", 0.5}};
    material["normalTexture"] = {{"index", 1}};
    material["extensions"]["DERMIS_materials_skin"] = skin;
    j["materials"] = json::array({material});
    json prim;
    prim["attributes"] = {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}};
    prim["indices"] = 3;
    prim["material"] = 0;
    j["meshes"] = json::array({{{"name", "skin_patch"}, {"primitives", json::array({prim})}}});
    // Camera: oblique, about 2.3 cm away, the patch filling the frame.
    const float camDist = 2.3f, camTilt = 0.6f;
    const Vec3 eye(0, -std::sin(camTilt) * camDist, std::cos(camTilt) * camDist);
    const Vec3 f = glm::normalize(-eye), r = glm::normalize(glm::cross(f, Vec3(0, 1, 0))),
               up = glm::cross(r, f);
    // Camera-to-world as a column-major matrix: columns r, up, -f, eye.
    j["cameras"] = {
        {{"name", "closeup"},
         {"type", "perspective"},
         {"perspective", {{"yfov", 0.55}, {"znear", 0.01}, {"zfar", 100}, {"aspectRatio", 1.0}}}}};
    const Vec3 sun = glm::normalize(
        Vec3(0.35f, 0.55f, 0.75f)); // near the mirror direction: highlights show the pores
    const Vec3 sz = sun, sx = glm::normalize(glm::cross(Vec3(0, 1, 0), sz)),
               sy = glm::cross(sz, sx);
    j["extensions"] = {{"KHR_lights_punctual",
                        {{"lights",
                          {{{"name", "sun"},
                            {"type", "directional"},
                            {"color", {1.0, 0.92, 0.82}},
                            {"intensity", 2.5}}}}}}};
    j["nodes"] = {
        {{"name", "skin_patch"}, {"mesh", 0}},
        {{"name", "camera"},
         {"camera", 0},
         {"matrix",
          {r.x, r.y, r.z, 0, up.x, up.y, up.z, 0, -f.x, -f.y, -f.z, 0, eye.x, eye.y, eye.z, 1}}},
        {{"name", "sun"},
         {"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}},
         {"matrix", {sx.x, sx.y, sx.z, 0, sy.x, sy.y, sy.z, 0, sz.x, sz.y, sz.z, 0, 0, 0, 0, 1}}}};
    j["scenes"] = {{{"nodes", {0, 1, 2}}}};
    j["scene"] = 0;
    const fs::path gltf = dir / "skin_patch.gltf";
    {
        std::ofstream f(gltf);
        f << j.dump(1);
        if (!f) return "demo: cannot write " + gltf.string();
    }
    out->gltfPath = gltf.string();
    out->skyPath = (dir / "sky.exr").string();

    // The USD form of the same asset (the mesh and material; lights and camera stay glTF's).
    SceneDesc scene;
    if (std::string e = loadGltf(out->gltfPath, GltfLoadOptions(), &scene); !e.empty())
        return "demo: " + e;
    SkinAssetMaps maps;
    maps.albedo = (dir / "albedo.png").string();
    maps.specularNormal = (dir / "specular_normal.png").string();
    maps.normalR = (dir / names[0]).string();
    maps.normalG = (dir / names[1]).string();
    maps.normalB = (dir / names[2]).string();
    SkinAssetParams params;
    params.specularIntensity = 0.4f;
    params.roughness = 0.22f;
    params.unitsPerMm = 0.1f;
    out->usdaPath = (dir / "skin_patch.usda").string();
    if (std::string e = writeSkinUsda(scene, maps, params, out->usdaPath); !e.empty())
        return "demo: " + e;
    return {};
}

} // namespace dermis
