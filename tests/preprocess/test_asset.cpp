// Asset output: the glTF (with the skin extension) and the .usda that use a map set.
#include "preprocess/jobs.h"
#include "preprocess/normalmap.h"
#include "preprocess_test_util.h"
#include "render/gltf_loader.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <sstream>

using namespace dermis;
using namespace dermis::test;
using nlohmann::json;

namespace {

// A unit quad: its JSON and its binary buffer (positions, uvs, indices).
std::pair<json, std::string> quad() {
    const float pos[12] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    const float uv[8] = {0, 1, 1, 1, 1, 0, 0, 0};
    const uint32_t idx[6] = {0, 1, 2, 0, 2, 3};
    std::string bin(reinterpret_cast<const char*>(pos), sizeof pos);
    bin.append(reinterpret_cast<const char*>(uv), sizeof uv);
    bin.append(reinterpret_cast<const char*>(idx), sizeof idx);
    json j;
    j["asset"] = {{"version", "2.0"}};
    j["buffers"] = {{{"byteLength", bin.size()}}};
    j["bufferViews"] = {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
                        {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 32}},
                        {{"buffer", 0}, {"byteOffset", 80}, {"byteLength", 24}}};
    j["accessors"] = {
        {{"bufferView", 0},
         {"componentType", 5126},
         {"count", 4},
         {"type", "VEC3"},
         {"min", {0, 0, 0}},
         {"max", {1, 1, 0}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", 4}, {"type", "VEC2"}},
        {{"bufferView", 2}, {"componentType", 5125}, {"count", 6}, {"type", "SCALAR"}}};
    json prim;
    prim["attributes"] = {{"POSITION", 0}, {"TEXCOORD_0", 1}};
    prim["indices"] = 2;
    json mesh;
    mesh["name"] = "quad";
    mesh["primitives"] = json::array({prim});
    j["meshes"] = json::array({mesh});
    j["nodes"] = {{{"mesh", 0}}};
    j["scenes"] = {{{"nodes", {0}}}};
    j["scene"] = 0;
    return {j, bin};
}

void writeGltf(const std::string& dir) {
    auto [j, bin] = quad();
    j["buffers"][0]["uri"] = "quad.bin";
    std::ofstream(dir + "/quad.bin", std::ios::binary) << bin;
    std::ofstream(dir + "/quad.gltf") << j.dump();
}

void writeGlb(const std::string& path) {
    auto [j, bin] = quad();
    std::string text = j.dump();
    while (text.size() % 4)
        text += ' ';
    while (bin.size() % 4)
        bin += '\0';
    auto u32 = [](uint32_t v) { return std::string(reinterpret_cast<const char*>(&v), 4); };
    const uint32_t total = 12 + 8 + uint32_t(text.size()) + 8 + uint32_t(bin.size());
    std::ofstream(path, std::ios::binary)
        << "glTF" << u32(2) << u32(total) << u32(uint32_t(text.size())) << u32(0x4E4F534Au) << text
        << u32(uint32_t(bin.size())) << u32(0x004E4942u) << bin;
}

void writeMaps(const std::string& dir) {
    fs::create_directories(dir);
    const Image n(8, 8, 3, 0.0f);
    Image up = n;
    for (int i = 0; i < 64; ++i)
        up.pixels[3 * i + 2] = 1;
    for (const char* stem : {"normal_r", "normal_g", "normal_b", "normal_specular"})
        ASSERT_EQ(writeNormalMap(dir + "/" + stem + ".exr", up, false), "");
    ASSERT_EQ(writeImageAtomic(dir + "/albedo_diffuse.exr", Image(8, 8, 3, 0.5f)), "");
}

std::string readText(const std::string& path) {
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

} // namespace

TEST(Asset, GltfAndUsdaUseEveryMap) {
    TempDir tmp;
    writeGltf(tmp.path());
    writeMaps(tmp / "maps");
    fs::create_directories(tmp / "out");
    AssetJob job;
    job.mesh = tmp / "quad.gltf";
    job.mapsDir = tmp / "maps";
    job.outputGltf = tmp / "out/skin.gltf";
    job.outputUsda = tmp / "out/skin.usda";
    job.params.unitsPerMm = 1;
    const JobOutcome r = runAssetJob(job);
    ASSERT_TRUE(r.ok) << (r.errors.empty() ? "" : r.errors[0]);
    // The engine reads the written glTF as skin with all four maps.
    SceneDesc scene;
    ASSERT_EQ(loadGltf(job.outputGltf, GltfLoadOptions(), &scene), "");
    ASSERT_EQ(scene.materials.size(), 1u);
    const MaterialDesc& m = scene.materials[0];
    EXPECT_EQ(m.type, MaterialType::Skin);
    for (int k = 0; k < 3; ++k)
        ASSERT_TRUE(m.diffuseNormal[k].present()) << k;
    ASSERT_TRUE(m.specularNormal.present());
    ASSERT_GE(m.diffuseColor.texture, 0);
    EXPECT_TRUE(fs::exists(scene.textures[m.diffuseNormal[0].texture].path));
    EXPECT_NEAR(m.scattering.unitsPerMm, 1.0f, 1e-6f);
    ASSERT_EQ(scene.meshes.size(), 1u);
    EXPECT_EQ(scene.meshes[0].positions.size(), 4u);
    // The .usda: the schema applied, its inputs connected to textures, st flipped to USD's t.
    const std::string usda = readText(job.outputUsda);
    EXPECT_NE(usda.find("prepend apiSchemas = [\"DermisSkinAPI\"]"), std::string::npos);
    for (const char* in : {"diffuseNormalR", "diffuseNormalG", "diffuseNormalB", "specularNormal"})
        EXPECT_NE(usda.find(std::string("inputs:dermis:") + in + ".connect"), std::string::npos)
            << in;
    EXPECT_NE(usda.find("normal3f inputs:normal.connect"), std::string::npos);
    EXPECT_NE(usda.find("(0, 0), (1, 0), (1, 1), (0, 1)"), std::string::npos); // 1 - v
    EXPECT_NE(usda.find("@../maps/normal_r.exr@"), std::string::npos);
    // Unchanged inputs: the second run is skipped.
    EXPECT_TRUE(runAssetJob(job).skipped);
}

TEST(Asset, GlbBufferIsWrittenBeside) {
    TempDir tmp;
    writeGlb(tmp / "quad.glb");
    writeMaps(tmp / "maps");
    AssetJob job;
    job.mesh = tmp / "quad.glb";
    job.mapsDir = tmp / "maps";
    job.outputGltf = tmp / "skin.gltf";
    const JobOutcome r = runAssetJob(job);
    ASSERT_TRUE(r.ok) << (r.errors.empty() ? "" : r.errors[0]);
    EXPECT_TRUE(fs::exists(tmp / "skin.bin"));
    SceneDesc scene;
    ASSERT_EQ(loadGltf(job.outputGltf, GltfLoadOptions(), &scene), "");
    EXPECT_EQ(scene.meshes.at(0).faceVertexIndices.size(), 6u);
}

TEST(Asset, BadInputWritesNothing) {
    TempDir tmp;
    writeGltf(tmp.path());
    fs::create_directories(tmp / "empty");
    AssetJob job;
    job.mesh = tmp / "quad.gltf";
    job.mapsDir = tmp / "empty";
    job.outputGltf = tmp / "skin.gltf";
    JobOutcome r = runAssetJob(job);
    EXPECT_FALSE(r.ok);
    EXPECT_NE(r.errors.at(0).find("no diffuse normal map"), std::string::npos);
    EXPECT_FALSE(fs::exists(tmp / "skin.gltf"));
    // The output over the input is refused.
    writeMaps(tmp / "maps");
    job.mapsDir = tmp / "maps";
    job.outputGltf = job.mesh;
    const std::string before = readText(job.mesh);
    r = runAssetJob(job);
    EXPECT_FALSE(r.ok);
    EXPECT_EQ(readText(job.mesh), before);
    // A corrupt mesh.
    std::ofstream(tmp / "bad.gltf") << "{ not json";
    job.mesh = tmp / "bad.gltf";
    job.outputGltf = tmp / "skin.gltf";
    r = runAssetJob(job);
    EXPECT_FALSE(r.ok);
    EXPECT_FALSE(fs::exists(tmp / "skin.gltf"));
}
