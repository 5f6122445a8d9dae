#include "common/render_helpers.h"
#include "render/gltf_loader.h"

#include <nlohmann/json.hpp>

#include <cstring>
#include <filesystem>
#include <fstream>

using namespace dermis;
using nlohmann::json;

namespace {

// A one-triangle glTF with an embedded (base64) buffer, so no side files.
json triangleGltf() {
    const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const float uv[6] = {0, 0, 1, 0, 0, 1};
    std::string bytes(reinterpret_cast<const char*>(pos), sizeof(pos));
    bytes.append(reinterpret_cast<const char*>(uv), sizeof(uv));
    static const char* b64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string enc;
    unsigned val = 0;
    int bits = -6;
    for (unsigned char c : bytes) {
        val = (val << 8) + c;
        bits += 8;
        while (bits >= 0) {
            enc.push_back(b64[(val >> bits) & 0x3F]);
            bits -= 6;
        }
    }
    if (bits > -6) enc.push_back(b64[((val << 8) >> (bits + 8)) & 0x3F]);
    while (enc.size() % 4)
        enc.push_back('=');
    json j;
    j["asset"] = {{"version", "2.0"}};
    j["buffers"] = {
        {{"byteLength", bytes.size()}, {"uri", "data:application/octet-stream;base64," + enc}}};
    j["bufferViews"] = {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
                        {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 24}}};
    j["accessors"] = {{{"bufferView", 0}, {"componentType", 5126}, {"count", 3}, {"type", "VEC3"}},
                      {{"bufferView", 1}, {"componentType", 5126}, {"count", 3}, {"type", "VEC2"}}};
    json prim;
    prim["attributes"] = {{"POSITION", 0}, {"TEXCOORD_0", 1}};
    prim["material"] = 0;
    json mesh;
    mesh["name"] = "tri";
    mesh["primitives"] = json::array({prim});
    j["meshes"] = json::array({mesh});
    json mat;
    mat["name"] = "m";
    mat["pbrMetallicRoughness"]["baseColorFactor"] = {0.5, 0.25, 0.125, 1};
    mat["pbrMetallicRoughness"]["roughnessFactor"] = 0.7;
    j["materials"] = json::array({mat});
    j["nodes"] = {{{"mesh", 0}, {"translation", {1, 2, 3}}}, {{"mesh", 0}, {"scale", {2, 2, 2}}}};
    j["scenes"] = {{{"nodes", {0, 1}}}};
    return j;
}

std::string write(const std::string& name, const std::string& text) {
    const std::string path = test::tempDir("gltf") + "/" + name;
    std::ofstream(path) << text;
    return path;
}

} // namespace

TEST(Gltf, LoadsMeshesTransformsAndMaterials) {
    SceneDesc s;
    ASSERT_EQ(loadGltf(write("tri.gltf", triangleGltf().dump()), GltfLoadOptions(), &s), "");
    ASSERT_EQ(s.meshes.size(), 1u); // one primitive, placed twice
    ASSERT_EQ(s.instances.size(), 2u);
    EXPECT_EQ(s.instances[0].transform[3], Vec4(1, 2, 3, 1));
    EXPECT_EQ(s.instances[1].transform[0][0], 2.0f);
    ASSERT_EQ(s.materials.size(), 1u);
    EXPECT_EQ(s.materials[0].diffuseColor.value, RGB(0.5f, 0.25f, 0.125f));
    EXPECT_FLOAT_EQ(s.materials[0].roughness.value, 0.7f);
    EXPECT_EQ(s.materials[0].type, MaterialType::PreviewSurface);
}

TEST(Gltf, SkinExtensionAndTextureTransform) {
    json j = triangleGltf();
    const std::string dir = test::tempDir("gltf-ext");
    Image img(4, 4, 3, 0.5f);
    ASSERT_EQ(writeImageAtomic(dir + "/n.png", img, 8), "");
    j["images"] = {{{"uri", "n.png"}}};
    j["textures"] = {{{"source", 0}}};
    j["extensionsUsed"] = {"DERMIS_materials_skin", "KHR_texture_transform"};
    json tt = {
        {"KHR_texture_transform", {{"offset", {0.5, 0}}, {"scale", {2, 2}}, {"rotation", 0}}}};
    j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0},
                                                                     {"extensions", tt}};
    j["materials"][0]["extensions"]["DERMIS_materials_skin"] = {
        {"diffuseNormalTextures", {{{"index", 0}}, {{"index", 0}, {"scale", 0.5}}, {{"index", 0}}}},
        {"specularNormalTexture", {{"index", 0}}},
        {"specularIntensity", 0.2},
        {"roughness", 0.35},
        {"scattering", {{"preset", "skin2"}, {"eta", 1.3}, {"unitsPerMm", 1}}}};
    const std::string path = dir + "/skin.gltf";
    std::ofstream(path) << j.dump();
    SceneDesc s;
    ASSERT_EQ(loadGltf(path, GltfLoadOptions(), &s), "");
    const MaterialDesc& m = s.materials[0];
    EXPECT_EQ(m.type, MaterialType::Skin);
    EXPECT_FLOAT_EQ(m.specularIntensity.value, 0.2f);
    EXPECT_FLOAT_EQ(m.roughness.value, 0.35f);
    EXPECT_TRUE(m.scattering.useCoefficients); // Jensen et al.'s Skin2
    EXPECT_FLOAT_EQ(m.scattering.sigmaSPrimeMm.y, 1.59f);
    EXPECT_FLOAT_EQ(m.scattering.sigmaAMm.z, 0.145f);
    EXPECT_FLOAT_EQ(m.scattering.eta, 1.3f);
    for (int k = 0; k < 3; ++k)
        EXPECT_TRUE(m.diffuseNormal[k].present());
    EXPECT_FLOAT_EQ(m.diffuseNormal[1].strength, 0.5f);
    EXPECT_TRUE(m.specularNormal.present());
    const TextureRef& base = s.textures[m.diffuseColor.texture];
    EXPECT_EQ(base.uvOffset, Vec2(0.5f, 0));
    EXPECT_EQ(base.uvScale, Vec2(2, 2));
    EXPECT_EQ(base.colorSpace, "srgb_texture");
    EXPECT_EQ(s.textures[m.diffuseNormal[0].texture].colorSpace, "raw");
}

TEST(Gltf, CamerasAndPunctualLights) {
    json j = triangleGltf();
    j["cameras"] = {{{"type", "perspective"},
                     {"name", "cam"},
                     {"perspective", {{"yfov", 0.5}, {"znear", 0.1}}}}};
    j["extensions"]["KHR_lights_punctual"]["lights"] = {{{"type", "directional"}, {"intensity", 3}},
                                                        {{"type", "point"}, {"intensity", 10}}};
    j["nodes"].push_back({{"camera", 0}, {"translation", {0, 0, 5}}});
    j["nodes"].push_back({{"extensions", {{"KHR_lights_punctual", {{"light", 0}}}}}});
    j["nodes"].push_back({{"extensions", {{"KHR_lights_punctual", {{"light", 1}}}}}});
    j["scenes"][0]["nodes"] = {0, 1, 2, 3, 4};
    SceneDesc s;
    ASSERT_EQ(loadGltf(write("cam.gltf", j.dump()), GltfLoadOptions(), &s), "");
    ASSERT_EQ(s.cameras.size(), 1u);
    EXPECT_EQ(s.cameraNames[0], "cam");
    EXPECT_NEAR(s.cameras[0].verticalFovDegrees, 0.5f * 180 / kPi, 1e-3f);
    ASSERT_EQ(s.lights.size(), 2u);
    EXPECT_EQ(s.lights[0].type, LightType::Distant);
    EXPECT_EQ(s.lights[1].type, LightType::Sphere);
    EXPECT_EQ(s.lights[1].radius, 0.0f);
}

TEST(Gltf, InvalidInputGivesAMessageNotACrash) {
    SceneDesc s;
    EXPECT_NE(loadGltf("/nonexistent/x.gltf", GltfLoadOptions(), &s).find("file not found"),
              std::string::npos);
    EXPECT_NE(
        loadGltf(write("bad.gltf", "{ this is not json"), GltfLoadOptions(), &s).find("invalid"),
        std::string::npos);
    // An accessor that reads past its buffer and an index past the vertices.
    json j = triangleGltf();
    j["accessors"][0]["count"] = 1000;
    EXPECT_NE(loadGltf(write("overrun.gltf", j.dump()), GltfLoadOptions(), &s), "");
    json k = triangleGltf();
    k["nodes"][0]["children"] = {0}; // a cycle
    k["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"] = {NAN, 0, 0, 1};
    const std::string msg = loadGltf(write("cycle.gltf", k.dump()), GltfLoadOptions(), &s);
    EXPECT_EQ(msg, "");
    const std::string glb = write("trunc.glb", "glTF\x02\x00\x00\x00garbage");
    EXPECT_NE(loadGltf(glb, GltfLoadOptions(), &s), "");
}

TEST(Gltf, UriNamingAFolderIsRefusedWithAMessage) {
    // A folder's size read as a file's is 2^63 - 1 on ext4: the loader must not try to read it.
    SceneDesc s;
    const std::string dir = test::tempDir("gltf");
    std::filesystem::create_directories(dir + "/textures");
    json j = triangleGltf();
    j["images"] = {{{"uri", "textures"}}};
    j["textures"] = {{{"source", 0}}};
    j["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] = {{"index", 0}};
    std::string msg;
    // An image: a warning, and the scene loads with the material's fallback colour.
    EXPECT_NO_THROW(msg = loadGltf(write("folder-image.gltf", j.dump()), GltfLoadOptions(), &s));
    EXPECT_EQ(msg, "");
    EXPECT_EQ(s.meshes.size(), 1u);
    // A buffer: the geometry is gone, so the load fails, saying why.
    json k = triangleGltf();
    k["buffers"][0]["uri"] = "textures";
    EXPECT_NO_THROW(msg = loadGltf(write("folder-buffer.gltf", k.dump()), GltfLoadOptions(), &s));
    EXPECT_NE(msg.find("not a file"), std::string::npos) << msg;
}

TEST(Gltf, NumbersBeyondIntAreClampedOrIgnored) {
    // Casting such a real to int is undefined: a refine level clamps, an index is ignored.
    SceneDesc s;
    json j = triangleGltf();
    j["meshes"][0]["extras"] = {{"dermis", {{"refineLevel", 8.9e44}}}};
    j["materials"][0]["extensions"]["DERMIS_materials_skin"] = {
        {"diffuseNormalTextures", {{{"index", -7.5e30}}, {{"index", 9e99}}, {{"index", 1e20}}}}};
    ASSERT_EQ(loadGltf(write("huge-numbers.gltf", j.dump()), GltfLoadOptions(), &s), "");
    ASSERT_FALSE(s.meshes.empty());
    EXPECT_EQ(s.meshes[0].refineLevel, 8);
    ASSERT_FALSE(s.materials.empty());
    for (int k = 0; k < 3; ++k)
        EXPECT_EQ(s.materials[0].diffuseNormal[k].texture, -1) << k;
}

TEST(Gltf, SharedHeadLoadsWhenPresent) {
    const std::string head = test::sharedDir() + "/data/lee-perry-smith/LeePerrySmith.glb";
    if (!std::filesystem::exists(head))
        GTEST_SKIP() << "shared data absent (" << head << "): skipped";
    SceneDesc s;
    ASSERT_EQ(loadGltf(head, GltfLoadOptions(), &s), "");
    ASSERT_EQ(s.meshes.size(), 1u);
    EXPECT_EQ(s.meshes[0].positions.size(), 9279u);
    EXPECT_EQ(s.meshes[0].faceVertexCounts.size(), 17684u);
    // Refined with Loop after welding: the seams do not tear (8,844 distinct positions).
    MeshDesc m = s.meshes[0];
    m.scheme = SubdivScheme::Loop;
    m.refineLevel = 1;
    RefineStats st;
    const TriMesh t = buildTriMesh(m, &st);
    EXPECT_TRUE(st.refined);
    EXPECT_EQ(t.triangleCount(), 17684u * 4);
}
