// The Hydra plugin's translation layer (plugin/translate.h), without OpenUSD:
// plain network / mesh / camera / light descriptions in, engine types out.
#include "plugin/translate.h"

#include "core/rng.h"
#include "render/camera.h"

#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

#include <glm/gtc/matrix_transform.hpp>

using namespace dermis;
using namespace dermis::hydra;

namespace {

bool anyWarningHas(const std::vector<std::string>& w, const std::string& s) {
    for (const std::string& m : w)
        if (m.find(s) != std::string::npos) return true;
    return false;
}

ShaderNode surface(std::map<std::string, ParamValue> params = {}) {
    ShaderNode n;
    n.id = "UsdPreviewSurface";
    n.params = std::move(params);
    return n;
}

ShaderNode uvTexture(const std::string& file, std::map<std::string, ParamValue> extra = {}) {
    ShaderNode n;
    n.id = "UsdUVTexture";
    n.params = std::move(extra);
    n.params["file"] = AssetPath{file, file};
    return n;
}

NetworkDesc network(const ShaderNode& s) {
    NetworkDesc net;
    net.name = "/Looks/M";
    net.nodes["/Looks/M/Surface"] = s;
    net.surface = "/Looks/M/Surface";
    return net;
}

// A UsdUVTexture node reading primvar `varname` through a primvar reader.
void addTexture(NetworkDesc& net, const std::string& path, ShaderNode tex,
                const std::string& varname = "st") {
    ShaderNode reader;
    reader.id = "UsdPrimvarReader_float2";
    reader.params["varname"] = varname;
    net.nodes[path + "_reader"] = reader;
    tex.connections["st"] = {path + "_reader", "result"};
    net.nodes[path] = tex;
}

const Vec4 kNormalScale(2, 2, 2, 1), kNormalBias(-1, -1, -1, 0);

ShaderNode normalTexture(const std::string& file) {
    return uvTexture(
        file,
        {{"scale", kNormalScale}, {"bias", kNormalBias}, {"sourceColorSpace", std::string("raw")}});
}

} // namespace

TEST(TranslateMaterial, UnauthoredInputsGetPreviewSurfaceDefaults) {
    const MaterialResult r = translateMaterialNetwork(network(surface()));
    ASSERT_TRUE(r.valid);
    EXPECT_TRUE(r.warnings.empty());
    const MaterialDesc& m = r.material;
    EXPECT_EQ(m.type, MaterialType::PreviewSurface);
    EXPECT_EQ(m.name, "/Looks/M");
    EXPECT_FLOAT_EQ(m.diffuseColor.value.x, 0.18f);
    EXPECT_FLOAT_EQ(m.roughness.value, 0.5f);
    EXPECT_FLOAT_EQ(m.ior.value, 1.5f);
    EXPECT_FLOAT_EQ(m.opacity.value, 1.0f);
    EXPECT_FLOAT_EQ(m.clearcoatRoughness.value, 0.01f);
    EXPECT_FALSE(m.useSpecularWorkflow);
    EXPECT_FALSE(m.normal.present());
    EXPECT_TRUE(r.textures.empty());
}

TEST(TranslateMaterial, AuthoredValuesAcceptCompatibleTypes) {
    const MaterialResult r = translateMaterialNetwork(network(surface({
        {"diffuseColor", Vec3(0.5f, 0.2f, 0.1f)},
        {"metallic", 1},            // an int for a float
        {"useSpecularWorkflow", 1}, // UsdPreviewSurface declares it int
        {"specularColor", 0.25f},   // a float broadcast to a colour
        {"opacityThreshold", 0.5f},
    })));
    ASSERT_TRUE(r.valid);
    EXPECT_TRUE(r.warnings.empty());
    EXPECT_EQ(r.material.diffuseColor.value, Vec3(0.5f, 0.2f, 0.1f));
    EXPECT_FLOAT_EQ(r.material.metallic.value, 1.0f);
    EXPECT_TRUE(r.material.useSpecularWorkflow);
    EXPECT_EQ(r.material.specularColor.value, Vec3(0.25f));
    EXPECT_FLOAT_EQ(r.material.opacityThreshold, 0.5f);
}

TEST(TranslateMaterial, WrongTypesWarnAndUseTheDefault) {
    const MaterialResult r = translateMaterialNetwork(network(surface({
        {"diffuseColor", std::string("red")},
        {"roughness", UnsupportedValue{"GfMatrix4d"}},
        {"ior", std::numeric_limits<float>::quiet_NaN()},
    })));
    ASSERT_TRUE(r.valid);
    EXPECT_EQ(r.material.diffuseColor.value, Vec3(0.18f));
    EXPECT_FLOAT_EQ(r.material.roughness.value, 0.5f);
    EXPECT_FLOAT_EQ(r.material.ior.value, 1.5f);
    EXPECT_TRUE(anyWarningHas(r.warnings, "'diffuseColor' is string"));
    EXPECT_TRUE(anyWarningHas(r.warnings, "GfMatrix4d"));
    EXPECT_TRUE(anyWarningHas(r.warnings, "'ior'"));
    EXPECT_TRUE(anyWarningHas(r.warnings, "/Looks/M"));
}

TEST(TranslateMaterial, TextureNodeBecomesTextureRef) {
    ShaderNode s = surface();
    s.connections["diffuseColor"] = {"/Looks/M/Tex", "rgb"};
    s.connections["roughness"] = {"/Looks/M/Tex", "g"}; // the same node, one texture
    NetworkDesc net = network(s);
    ShaderNode tex = uvTexture("/tex/albedo.png", {{"wrapS", std::string("repeat")},
                                                   {"wrapT", std::string("clamp")},
                                                   {"scale", Vec4(2, 2, 2, 1)},
                                                   {"bias", Vec4(0.1f)},
                                                   {"fallback", Vec4(0.3f, 0.3f, 0.3f, 1)},
                                                   {"sourceColorSpace", std::string("sRGB")}});
    ShaderNode xf;
    xf.id = "UsdTransform2d";
    xf.params = {{"scale", Vec2(2, 3)}, {"rotation", 90.0f}, {"translation", Vec2(0.5f, 0.25f)}};
    ShaderNode reader;
    reader.id = "UsdPrimvarReader_float2";
    reader.params["varname"] = std::string("uv1");
    xf.connections["in"] = {"/Looks/M/Reader", "result"};
    tex.connections["st"] = {"/Looks/M/Xf", "result"};
    net.nodes["/Looks/M/Tex"] = tex;
    net.nodes["/Looks/M/Xf"] = xf;
    net.nodes["/Looks/M/Reader"] = reader;

    const MaterialResult r = translateMaterialNetwork(net);
    ASSERT_TRUE(r.valid);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
    ASSERT_EQ(r.textures.size(), 1u);
    EXPECT_EQ(r.material.diffuseColor.texture, 0);
    EXPECT_EQ(r.material.roughness.texture, 0);
    EXPECT_EQ(r.material.roughness.channel, 1);
    const TextureRef& t = r.textures[0];
    EXPECT_EQ(t.path, "/tex/albedo.png");
    EXPECT_EQ(t.wrapS, TextureWrap::Repeat);
    EXPECT_EQ(t.wrapT, TextureWrap::Clamp);
    EXPECT_EQ(t.scale, Vec4(2, 2, 2, 1));
    EXPECT_EQ(t.bias, Vec4(0.1f));
    EXPECT_EQ(t.fallback, Vec4(0.3f, 0.3f, 0.3f, 1));
    EXPECT_EQ(t.colorSpace, "sRGB");
    EXPECT_TRUE(t.flipV);
    EXPECT_EQ(t.uvScale, Vec2(2, 3));
    EXPECT_EQ(t.uvOffset, Vec2(0.5f, 0.25f));
    EXPECT_NEAR(t.uvRotation, kPi / 2, 1e-6f);
    EXPECT_EQ(r.uvPrimvar, "uv1");
}

TEST(TranslateMaterial, WrapAndColorSpaceDefaultsFollowStorm) {
    ShaderNode s = surface();
    s.connections["diffuseColor"] = {"/Looks/M/Tex", "rgb"};
    NetworkDesc net = network(s);
    addTexture(net, "/Looks/M/Tex",
               uvTexture("/tex/a.png", {{"colorSpace:file", std::string("lin_rec709")}}));
    const MaterialResult r = translateMaterialNetwork(net);
    ASSERT_EQ(r.textures.size(), 1u);
    EXPECT_EQ(r.textures[0].wrapS, TextureWrap::Black); // useMetadata without metadata
    EXPECT_EQ(r.textures[0].colorSpace,
              "lin_rec709"); // "auto" defers to the attribute's colorSpace
    EXPECT_EQ(r.textures[0].fallback, Vec4(0, 0, 0, 1));
}

TEST(TranslateMaterial, MissingTextureWarnsNamingMaterialAndFileAndUsesFallback) {
    ShaderNode s = surface();
    s.connections["diffuseColor"] = {"/Looks/M/Tex", "rgb"};
    NetworkDesc net = network(s);
    ShaderNode tex;
    tex.id = "UsdUVTexture";
    tex.params["file"] = AssetPath{"textures/missing.png", ""}; // the resolver found nothing
    tex.params["fallback"] = Vec4(0.9f, 0.1f, 0.1f, 1);
    addTexture(net, "/Looks/M/Tex", tex);
    const MaterialResult r = translateMaterialNetwork(net);
    ASSERT_TRUE(r.valid);
    EXPECT_TRUE(r.textures.empty());
    EXPECT_EQ(r.material.diffuseColor.texture, -1);
    EXPECT_EQ(r.material.diffuseColor.value, Vec3(0.9f, 0.1f, 0.1f));
    EXPECT_TRUE(anyWarningHas(r.warnings, "textures/missing.png"));
    EXPECT_TRUE(anyWarningHas(r.warnings, "/Looks/M"));
}

TEST(TranslateMaterial, SkinInputsMakeASkinMaterialWithDefaults) {
    ShaderNode s = surface({{"diffuseColor", Vec3(0.6f, 0.4f, 0.3f)}});
    const char* files[4] = {"r.exr", "g.exr", "b.exr", "spec.exr"};
    const char* inputs[4] = {"dermis:diffuseNormalR", "dermis:diffuseNormalG",
                             "dermis:diffuseNormalB", "dermis:specularNormal"};
    for (int k = 0; k < 4; ++k)
        s.connections[inputs[k]] = {std::string("/Looks/M/N") + files[k], "rgb"};
    s.connections["normal"] = {"/Looks/M/Nspec.exr", "rgb"};
    NetworkDesc net = network(s);
    for (int k = 0; k < 4; ++k)
        addTexture(net, std::string("/Looks/M/N") + files[k],
                   normalTexture(std::string("/t/") + files[k]));
    const MaterialResult r = translateMaterialNetwork(net);
    ASSERT_TRUE(r.valid);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
    const MaterialDesc& m = r.material;
    EXPECT_EQ(m.type, MaterialType::Skin);
    // Unauthored skin inputs take the engine's own skin defaults, and the stage's units.
    const MaterialDesc def = MaterialDesc::defaultSkin();
    EXPECT_FLOAT_EQ(m.roughness.value, def.roughness.value);
    EXPECT_FLOAT_EQ(m.ior.value, def.ior.value);
    EXPECT_FLOAT_EQ(m.specularIntensity.value, def.specularIntensity.value);
    EXPECT_FLOAT_EQ(m.scattering.unitsPerMm, kUsdDefaultUnitsPerMm);
    EXPECT_FALSE(r.unitsPerMmAuthored); // the stage's units will apply
    EXPECT_EQ(m.shadingMode, def.shadingMode);
    EXPECT_EQ(m.diffuseColor.value, Vec3(0.6f, 0.4f, 0.3f));
    ASSERT_EQ(r.textures.size(), 4u);
    for (int k = 0; k < 3; ++k) {
        ASSERT_TRUE(m.diffuseNormal[k].present());
        EXPECT_EQ(r.textures[size_t(m.diffuseNormal[k].texture)].path,
                  std::string("/t/") + files[k]);
    }
    EXPECT_TRUE(hasDistinctChannelNormals(m));
    EXPECT_EQ(m.specularNormal.texture, m.normal.texture); // one node, one texture
    const TextureRef& t = r.textures[size_t(m.specularNormal.texture)];
    EXPECT_EQ(t.scale, kNormalScale);
    EXPECT_EQ(t.bias, kNormalBias);
    EXPECT_EQ(t.colorSpace, "raw");
}

TEST(TranslateMaterial, SkinScalarsAndSwitch) {
    MaterialResult r = translateMaterialNetwork(network(surface({{"dermis:skin", true}})));
    EXPECT_EQ(r.material.type, MaterialType::Skin);
    EXPECT_FLOAT_EQ(r.material.roughness.value, 0.3f); // not the preview surface's 0.5

    r = translateMaterialNetwork(network(surface({{"dermis:specularIntensity", 0.3f},
                                                  {"dermis:roughness", 0.35f},
                                                  {"dermis:ior", 1.45f},
                                                  {"dermis:unitsPerMm", 1.0f}})));
    EXPECT_EQ(r.material.type, MaterialType::Skin);
    EXPECT_FLOAT_EQ(r.material.specularIntensity.value, 0.3f);
    EXPECT_FLOAT_EQ(r.material.roughness.value, 0.35f);
    EXPECT_FLOAT_EQ(r.material.ior.value, 1.45f);
    EXPECT_FLOAT_EQ(r.material.scattering.unitsPerMm, 1.0f);

    // Authored false turns the extension off whatever else is authored.
    r = translateMaterialNetwork(
        network(surface({{"dermis:skin", false}, {"dermis:roughness", 0.35f}})));
    EXPECT_EQ(r.material.type, MaterialType::PreviewSurface);
    EXPECT_FLOAT_EQ(r.material.roughness.value, 0.5f);

    r = translateMaterialNetwork(network(surface({{"dermis:sheen", 1.0f}})));
    EXPECT_TRUE(anyWarningHas(r.warnings, "dermis:sheen"));
}

TEST(TranslateMaterial, UnusableSurfacesAreInvalid) {
    ShaderNode other;
    other.id = "ND_standard_surface_surfaceshader";
    EXPECT_FALSE(translateMaterialNetwork(network(other)).valid);
    NetworkDesc empty;
    empty.name = "/Looks/Empty";
    const MaterialResult r = translateMaterialNetwork(empty);
    EXPECT_FALSE(r.valid);
    EXPECT_TRUE(anyWarningHas(r.warnings, "/Looks/Empty"));
    // A connection to a node that is not in the network.
    ShaderNode s = surface();
    s.connections["diffuseColor"] = {"/nowhere", "rgb"};
    const MaterialResult d = translateMaterialNetwork(network(s));
    EXPECT_TRUE(d.valid);
    EXPECT_TRUE(anyWarningHas(d.warnings, "/nowhere"));
}

TEST(TranslateMaterial, AppendMaterialRebasesTextureIndices) {
    SceneDesc scene;
    scene.textures.resize(3);
    MaterialDesc m;
    m.diffuseColor.texture = 0;
    m.diffuseNormal[2].texture = 1;
    m.opacity.primvar = 1;
    m.roughness.primvar = 0;
    m.metallic.primvar = 7; // not in the list: no primvar
    PrimvarSlots slots;
    EXPECT_EQ(slots.slot("first"), 1) << "slot 0 is the vertex colours'";
    const int i = appendMaterial(scene, m, {TextureRef(), TextureRef()}, {"mask", "first"}, slots);
    EXPECT_EQ(i, 0);
    EXPECT_EQ(scene.textures.size(), 5u);
    EXPECT_EQ(scene.materials[0].diffuseColor.texture, 3);
    EXPECT_EQ(scene.materials[0].diffuseNormal[2].texture, 4);
    EXPECT_EQ(scene.materials[0].roughness.texture, -1);
    // Primvar indices become the scene's slots, one per name.
    EXPECT_EQ(scene.materials[0].opacity.primvar, 1);
    EXPECT_EQ(scene.materials[0].roughness.primvar, 2);
    EXPECT_EQ(scene.materials[0].metallic.primvar, -1);
    EXPECT_EQ(scene.materials[0].diffuseColor.primvar, -1);
    EXPECT_EQ(slots.slot("mask"), 2);
}

namespace {

MeshInput quad() {
    MeshInput in;
    in.name = "/World/Quad";
    in.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    in.faceVertexCounts = {4};
    in.faceVertexIndices = {0, 1, 2, 3};
    return in;
}

PrimvarInput primvar(Interpolation i, int components, std::vector<float> values) {
    PrimvarInput p;
    p.interpolation = i;
    p.components = components;
    p.values = std::move(values);
    return p;
}

} // namespace

TEST(TranslateMesh, EmptyMeshesAreNotRenderable) {
    MeshInput in;
    in.name = "/World/Empty";
    const MeshResult r = translateMesh(in);
    EXPECT_FALSE(r.renderable);
    EXPECT_TRUE(anyWarningHas(r.warnings, "/World/Empty"));
    MeshInput nan = quad();
    for (Vec3& p : nan.points)
        p = Vec3(std::numeric_limits<float>::quiet_NaN());
    EXPECT_FALSE(translateMesh(nan).renderable);
}

TEST(TranslateMesh, CopiesTopologyAndPrimvars) {
    MeshInput in = quad();
    in.primvars["st"] = primvar(Interpolation::FaceVarying, 2, {0, 0, 1, 0, 1, 1, 0, 1});
    in.primvars["normals"] =
        primvar(Interpolation::Vertex, 3, {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1});
    in.primvars["displayColor"] = primvar(Interpolation::Constant, 3, {0.2f, 0.4f, 0.6f});
    in.primvars["displayOpacity"] = primvar(Interpolation::Constant, 1, {0.5f});
    const MeshResult r = translateMesh(in);
    ASSERT_TRUE(r.renderable);
    EXPECT_TRUE(r.warnings.empty());
    EXPECT_EQ(r.mesh.name, "/World/Quad");
    EXPECT_EQ(r.mesh.faceVertexIndices, (std::vector<int>{0, 1, 2, 3}));
    ASSERT_EQ(r.mesh.normals.size(), 4u);
    EXPECT_FALSE(r.mesh.normalsFaceVarying);
    const UvSet* uv = chooseUvSet(r, "st");
    ASSERT_NE(uv, nullptr);
    EXPECT_TRUE(uv->faceVarying);
    EXPECT_EQ(uv->uvs[2], Vec2(1, 1));
    EXPECT_EQ(r.displayColor, Vec3(0.2f, 0.4f, 0.6f));
    EXPECT_FLOAT_EQ(r.displayOpacity, 0.5f);
    EXPECT_EQ(chooseUvSet(r, "other"), uv); // falls back to st
}

TEST(TranslateMesh, LeftHandedFacesAreReversedWithTheirFaceVaryingData) {
    MeshInput in = quad();
    in.leftHanded = true;
    in.primvars["st"] = primvar(Interpolation::FaceVarying, 2, {0, 0, 1, 0, 1, 1, 0, 1});
    const MeshResult r = translateMesh(in);
    EXPECT_EQ(r.mesh.faceVertexIndices, (std::vector<int>{0, 3, 2, 1}));
    const UvSet* uv = chooseUvSet(r, "st");
    ASSERT_NE(uv, nullptr);
    // Corner k still carries the uv of the vertex it names.
    EXPECT_EQ(uv->uvs[1], Vec2(0, 1));
    EXPECT_EQ(uv->uvs[3], Vec2(1, 0));
}

TEST(TranslateMesh, UniformAndConstantPrimvarsBecomePerCorner) {
    MeshInput in;
    in.name = "/World/Two";
    in.points = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0, 0}};
    in.faceVertexCounts = {4, 3};
    in.faceVertexIndices = {0, 1, 2, 3, 1, 4, 2};
    in.primvars["normals"] = primvar(Interpolation::Uniform, 3, {0, 0, 1, 0, 0, -1});
    in.primvars["st"] = primvar(Interpolation::Constant, 2, {0.5f, 0.5f});
    in.primvars["displayColor"] = primvar(Interpolation::Uniform, 3, {1, 0, 0, 0, 0, 1});
    const MeshResult r = translateMesh(in);
    ASSERT_EQ(r.mesh.normals.size(), 7u);
    EXPECT_TRUE(r.mesh.normalsFaceVarying);
    EXPECT_EQ(r.mesh.normals[5], Vec3(0, 0, -1));
    EXPECT_EQ(r.uvSets.count("st"), 0u); // a constant st is no uv set
    // A uniform displayColor: each face's corners carry its colour; its mean is the fallback.
    const PrimvarSet& colors = r.primvarSets.at("displayColor");
    ASSERT_EQ(colors.values.size(), 7u);
    EXPECT_TRUE(colors.faceVarying);
    EXPECT_EQ(colors.values[0], Vec4(1, 0, 0, 0));
    EXPECT_EQ(colors.values[6], Vec4(0, 0, 1, 0));
    EXPECT_TRUE(r.displayColorVaries);
    EXPECT_EQ(r.displayColor, Vec3(0.5f, 0, 0.5f));
    EXPECT_FALSE(anyWarningHas(r.warnings, "displayColor"));
}

TEST(TranslateMesh, DisplayColorAndOpacityAtEveryInterpolationAreReadByTheFallbackOnly) {
    MeshInput in = quad();
    in.primvars["displayColor"] =
        primvar(Interpolation::Vertex, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1, 2, 2, NAN});
    in.primvars["displayOpacity"] = primvar(Interpolation::Vertex, 1, {1, 0.5f, 0.25f, 0});
    MeshResult r = translateMesh(in);
    const PrimvarSet& colors = r.primvarSets.at("displayColor");
    ASSERT_EQ(colors.values.size(), 4u);
    EXPECT_FALSE(colors.faceVarying);
    EXPECT_EQ(colors.values[1], Vec4(0, 1, 0, 0));
    EXPECT_EQ(colors.values[3], Vec4(0)) << "a NaN value is read as 0";
    EXPECT_TRUE(anyWarningHas(r.warnings, "primvar 'displayColor' has 1 NaN/Inf value(s)"));
    EXPECT_EQ(r.primvarSets.at("displayOpacity").values[1], Vec4(0.5f)) << "a scalar fills all";
    EXPECT_FLOAT_EQ(r.displayOpacity, 0.4375f);
    // The fallback material reads both per point, their means as the readers' fallbacks.
    MaterialResult fallback = fallbackMaterial(r);
    ASSERT_TRUE(fallback.valid);
    EXPECT_EQ(fallback.primvars, (std::vector<std::string>{"displayColor", "displayOpacity"}));
    EXPECT_EQ(fallback.material.diffuseColor.primvar, 0);
    EXPECT_EQ(fallback.material.opacity.primvar, 1);
    EXPECT_FLOAT_EQ(fallback.material.opacity.value, 0.4375f);
    EXPECT_FALSE(fallback.material.tintByVertexColor);

    in.primvars["displayColor"] =
        primvar(Interpolation::FaceVarying, 3, {1, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 1});
    in.primvars.erase("displayOpacity");
    r = translateMesh(in);
    EXPECT_TRUE(r.primvarSets.at("displayColor").faceVarying);
    EXPECT_EQ(r.primvarSets.at("displayColor").values[2], Vec4(0, 0, 1, 0));
    EXPECT_EQ(fallbackMaterial(r).primvars, std::vector<std::string>{"displayColor"});
    // The wrong count: a warning naming the primvar, and its mean, constant, on the fallback.
    in.primvars["displayColor"] = primvar(Interpolation::Vertex, 3, {1, 0, 0, 0, 0, 1});
    r = translateMesh(in);
    EXPECT_FALSE(r.displayColorVaries);
    EXPECT_EQ(r.displayColor, Vec3(0.5f, 0, 0.5f));
    EXPECT_TRUE(anyWarningHas(r.warnings, "primvar 'displayColor' vertex primvar has 2 values"));
    fallback = fallbackMaterial(r);
    EXPECT_TRUE(fallback.primvars.empty());
    EXPECT_EQ(fallback.material.diffuseColor.value, RGB(0.5f, 0, 0.5f));
    // A constant one is no per-point primvar of the fallback.
    in.primvars["displayColor"] = primvar(Interpolation::Constant, 3, {0.2f, 0.3f, 0.4f});
    EXPECT_TRUE(fallbackMaterial(translateMesh(in)).primvars.empty());
    // A material network ignores displayColor.
    EXPECT_FALSE(translateMaterialNetwork(network(surface())).material.tintByVertexColor);
}

// UsdPrimvarReader_float, _float2, _float3 and _float4 on any input: the mesh's primvar of that
// name (any interpolation, indices applied) at each point, the reader's fallback where the mesh
// has none.
TEST(TranslateMesh, PrimvarReadersOnAnyInputReadTheMeshsPrimvars) {
    ShaderNode s = surface();
    NetworkDesc net = network(s);
    auto addReader = [&](const std::string& input, const std::string& type, const std::string& var,
                         ParamValue fallback) {
        const std::string path = "/Looks/M/" + input;
        net.nodes[net.surface].connections[input] = {path, "result"};
        ShaderNode reader;
        reader.id = "UsdPrimvarReader_" + type;
        if (!var.empty()) reader.params["varname"] = var;
        reader.params["fallback"] = fallback;
        net.nodes[path] = reader;
    };
    addReader("diffuseColor", "float3", "tint", Vec3(0.2f, 0.3f, 0.4f));
    addReader("opacity", "float", "mask", 0.75f);
    addReader("roughness", "float4", "mask", Vec4(0.3f, 0, 0, 1)); // one primvar, two readers
    addReader("emissiveColor", "float", "glow", 0.1f);             // a scalar as a colour
    addReader("metallic", "float", "", 0.6f);                      // no varname
    const MaterialResult m = translateMaterialNetwork(net);
    ASSERT_TRUE(m.valid);
    EXPECT_EQ(m.primvars, (std::vector<std::string>{"tint", "glow", "mask"}));
    EXPECT_EQ(m.material.diffuseColor.primvar, 0);
    EXPECT_EQ(m.material.diffuseColor.value, RGB(0.2f, 0.3f, 0.4f)) << "the reader's fallback";
    EXPECT_EQ(m.material.emissiveColor.primvar, 1);
    EXPECT_EQ(m.material.emissiveColor.value, RGB(0.1f));
    EXPECT_EQ(m.material.opacity.primvar, 2);
    EXPECT_EQ(m.material.opacity.value, 0.75f);
    EXPECT_EQ(m.material.roughness.primvar, 2);
    EXPECT_EQ(m.material.roughness.value, 0.3f);
    EXPECT_EQ(m.material.metallic.primvar, -1);
    EXPECT_EQ(m.material.metallic.value, 0.6f) << "without a varname the input is the fallback";
    EXPECT_TRUE(anyWarningHas(m.warnings, "reader '/Looks/M/metallic': no varname"));
    EXPECT_FALSE(m.material.tintByVertexColor);

    MeshInput in = quad();
    in.primvars["tint"] = primvar(Interpolation::Vertex, 3, {1, 0, 0, 0, 1, 0, 0, 0, 1, 2, 2, 2});
    in.primvars["mask"] = primvar(Interpolation::Uniform, 1, {0.5f});
    in.primvars["short"] = primvar(Interpolation::Uniform, 3, {1, 1, 1, 0, 0, 0});
    const MeshResult r = translateMesh(in);
    PrimvarSlots slots;
    std::vector<std::string> missing;
    const std::vector<MeshPrimvar> pvs =
        meshPrimvars(r, {"tint", "mask", "short", "glow"}, slots, &missing);
    ASSERT_EQ(pvs.size(), 2u);
    EXPECT_EQ(missing, (std::vector<std::string>{"glow", "short"})) << "2 uniform values, 1 face";
    EXPECT_EQ(pvs[0].slot, slots.slot("mask"));
    EXPECT_EQ(pvs[0].values, std::vector<Vec4>(4, Vec4(0.5f))) << "uniform: per corner";
    EXPECT_TRUE(pvs[0].faceVarying);
    EXPECT_EQ(pvs[1].slot, slots.slot("tint"));
    EXPECT_EQ(pvs[1].values[3], Vec4(2, 2, 2, 0)) << "values as authored: shading clamps";
    EXPECT_FALSE(pvs[1].faceVarying);
}

TEST(TranslateMesh, BadPrimvarsWarnNamingThePrimAndAreIgnored) {
    MeshInput in = quad();
    in.primvars["normals"] = primvar(Interpolation::Vertex, 2, {0, 0, 1, 0, 1, 1, 0, 1});
    in.primvars["st"] = primvar(Interpolation::FaceVarying, 2, {0, 0, 1}); // too short
    in.primvars["displayColor"] = PrimvarInput{Interpolation::Constant, 0, {}, "string"};
    const MeshResult r = translateMesh(in);
    EXPECT_TRUE(r.renderable);
    EXPECT_TRUE(r.mesh.normals.empty());
    EXPECT_TRUE(r.uvSets.empty());
    EXPECT_TRUE(anyWarningHas(r.warnings, "/World/Quad': primvar 'normals'"));
    EXPECT_TRUE(anyWarningHas(r.warnings, "primvar 'st'"));
    EXPECT_TRUE(anyWarningHas(r.warnings, "primvar 'displayColor'"));
}

TEST(TranslateMesh, SubdivisionSettingsAndCreases) {
    MeshInput in = quad();
    in.scheme = "catmullClark";
    in.refineLevel = 12;
    in.vertexInterpolationRule = "edgeOnly";
    in.faceVaryingInterpolationRule = "all";
    in.creaseIndices = {0, 1, 2, 2, 3};
    in.creaseLengths = {3, 2};
    in.creaseSharpnesses = {4, 7}; // one per crease
    in.cornerIndices = {0};
    in.cornerSharpnesses = {5};
    in.primvars["normals"] =
        primvar(Interpolation::Vertex, 3, {0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1});
    MeshResult r = translateMesh(in);
    EXPECT_TRUE(r.mesh.normals.empty()); // subdivision defines its own normals
    EXPECT_EQ(r.mesh.scheme, SubdivScheme::CatmullClark);
    EXPECT_EQ(r.mesh.refineLevel, 8);
    EXPECT_EQ(r.mesh.boundary, BoundaryInterpolation::EdgeOnly);
    EXPECT_EQ(r.mesh.fvarInterpolation, FVarInterpolation::All);
    EXPECT_EQ(r.mesh.creaseIndices, (std::vector<int>{0, 1, 1, 2, 2, 3}));
    EXPECT_EQ(r.mesh.creaseSharpness, (std::vector<float>{4, 4, 7}));
    EXPECT_EQ(r.mesh.cornerIndices, (std::vector<int>{0}));

    in.creaseSharpnesses = {1, 2, 3}; // one per edge
    r = translateMesh(in);
    EXPECT_EQ(r.mesh.creaseSharpness, (std::vector<float>{1, 2, 3}));

    in.scheme = "none";
    EXPECT_EQ(translateMesh(in).mesh.refineLevel, 0);
    in.scheme = "sqrt3";
    EXPECT_TRUE(anyWarningHas(translateMesh(in).warnings, "sqrt3"));
}

TEST(TranslateMesh, NanPointsAndBadCountsWarn) {
    MeshInput in = quad();
    in.points[2] = Vec3(std::numeric_limits<float>::infinity());
    in.faceVertexCounts = {4, 5};
    const MeshResult r = translateMesh(in);
    EXPECT_TRUE(r.renderable);
    EXPECT_TRUE(anyWarningHas(r.warnings, "NaN or infinite"));
    EXPECT_TRUE(anyWarningHas(r.warnings, "exceed"));
}

// A strip of six quads, as a head mesh's skin, lips and eyes share one mesh.
MeshInput strip() {
    MeshInput in;
    in.name = "/Head/Mesh";
    for (int i = 0; i <= 6; ++i) {
        in.points.push_back(Vec3(float(i), 0, 0));
        in.points.push_back(Vec3(float(i), 1, 0));
    }
    for (int f = 0; f < 6; ++f) {
        in.faceVertexCounts.push_back(4);
        for (int v : {2 * f, 2 * f + 2, 2 * f + 3, 2 * f + 1})
            in.faceVertexIndices.push_back(v);
    }
    return in;
}

TEST(TranslateMesh, GeomSubsetsGiveFacesTheirMaterials) {
    MeshInput in = strip();
    in.subsets = {{"/Head/Mesh/lips", "/Looks/Lips", {1, 2}},
                  {"/Head/Mesh/unbound", "", {3}}, // no binding: the mesh's material
                  {"/Head/Mesh/eyes", "/Looks/Eyes", {4}},
                  {"/Head/Mesh/moreLips", "/Looks/Lips", {5}}}; // same material: same index
    in.invisibleFaces = {0};
    const MeshResult r = translateMesh(in);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
    EXPECT_EQ(r.subsetMaterials, (std::vector<std::string>{"/Looks/Lips", "/Looks/Eyes"}));
    EXPECT_EQ(r.faceSubsetMaterial, (std::vector<int>{-1, 0, 0, -1, 1, 0}));
    EXPECT_EQ(r.mesh.holeFaces, (std::vector<int>{0})); // an invisible subset is not rendered

    // Scene indices: the eyes' material is not in the scene (invalid): the mesh's applies.
    const auto scene = [](const std::string& path) { return path == "/Looks/Lips" ? 7 : -1; };
    EXPECT_EQ(faceMaterials(r, scene), (std::vector<int>{-1, 7, 7, -1, -1, 7}));
    EXPECT_TRUE(faceMaterials(r, [](const std::string&) { return -1; }).empty());
    EXPECT_TRUE(faceMaterials(translateMesh(strip()), scene).empty()); // no subsets
}

TEST(TranslateMesh, BadGeomSubsetsWarnNamingTheSubsetAndNeverCrash) {
    MeshInput in = strip();
    in.subsets = {{"/Head/Mesh/lips", "/Looks/Lips", {1, 6, -3, 2}},
                  {"/Head/Mesh/eyes", "/Looks/Eyes", {2, 3}}};
    const MeshResult r = translateMesh(in);
    EXPECT_TRUE(anyWarningHas(r.warnings, "mesh '/Head/Mesh': GeomSubset '/Head/Mesh/lips': 2 "
                                          "face index(es) outside 0..5; ignored"));
    EXPECT_TRUE(anyWarningHas(r.warnings, "GeomSubset '/Head/Mesh/eyes': 1 face(s) are in an "
                                          "earlier subset too"));
    EXPECT_EQ(r.faceSubsetMaterial, (std::vector<int>{-1, 0, 0, 1, -1, -1})); // first wins
    // A subset with nothing in range adds no material.
    in.subsets = {{"/Head/Mesh/lost", "/Looks/Lost", {99}}};
    const MeshResult lost = translateMesh(in);
    EXPECT_TRUE(lost.subsetMaterials.empty());
    EXPECT_TRUE(lost.faceSubsetMaterial.empty());
}

TEST(TranslateLight, LightLinkCollectionsBecomeGroupsOfPrims) {
    std::vector<std::string> warnings;
    const LightLinkGroups groups({"", "/Rim.collection:lightLink", "/Key.collection:shadowLink"},
                                 &warnings);
    EXPECT_TRUE(warnings.empty());
    EXPECT_EQ(groups.group(""), -1) << "no collection: every prim";
    EXPECT_EQ(groups.group("/Key.collection:shadowLink"), 0); // in name order
    EXPECT_EQ(groups.group("/Rim.collection:lightLink"), 1);
    EXPECT_EQ(groups.group("/Other.collection:lightLink"), -1);
    EXPECT_EQ(groups.groupsOf({"/Rim.collection:lightLink", "/Unknown"}), 2u);
    EXPECT_EQ(groups.groupsOf({"/Key.collection:shadowLink", "/Rim.collection:lightLink"}), 3u);
    EXPECT_EQ(groups.groupsOf({}), 0u);
    // More collections than groups: the last in name order link everything, with a warning.
    std::set<std::string> many;
    for (int i = 0; i < kMaxLightGroups + 3; ++i)
        many.insert("/L" + std::to_string(100 + i));
    const LightLinkGroups capped(many, &warnings);
    EXPECT_TRUE(anyWarningHas(warnings, "the last 3 in name order link every prim"));
    EXPECT_EQ(capped.group("/L100"), 0);
    EXPECT_EQ(capped.group("/L" + std::to_string(100 + kMaxLightGroups)), -1);
}

TEST(TranslateCamera, ReproducesHydraProjection) {
    // A Hydra perspective frustum (Gf row-vector matrices), off-centre.
    const double n = 0.1, f = 100, l = -0.06, r = 0.1, b = -0.05, t = 0.05;
    Matrix4d proj{};
    proj[0] = 2 * n / (r - l);
    proj[5] = 2 * n / (t - b);
    proj[8] = (r + l) / (r - l);
    proj[9] = (t + b) / (t - b);
    proj[10] = -(f + n) / (f - n);
    proj[11] = -1;
    proj[14] = -2 * f * n / (f - n);
    // World to view: the camera sits at (1, 2, 3) looking down -z.
    Matrix4d view{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -1, -2, -3, 1};
    const CameraDesc cam = cameraFromHydra(view, proj, 0, 0, 0);
    EXPECT_FALSE(cam.orthographic);
    EXPECT_NEAR(cam.nearClip, n, 1e-5);
    EXPECT_NEAR(cam.farClip, f, 1e-2);
    EXPECT_NEAR(cam.cameraToWorld[3][0], 1, 1e-6);
    EXPECT_NEAR(cam.cameraToWorld[3][2], 3, 1e-6);
    // The top-left corner ray of the film goes through (l, t) on the near plane.
    Camera c(cam, 100, 50);
    const Ray ray = c.generateRay(0, 0, Vec2(0));
    const Vec3 expected = glm::normalize(Vec3(float(l / n), float(t / n), -1));
    EXPECT_NEAR(ray.d.x, expected.x, 1e-5);
    EXPECT_NEAR(ray.d.y, expected.y, 1e-5);
    EXPECT_NEAR(ray.o.x, 1, 1e-6);

    // Depth: near -> 0, far -> 1, a miss -> 1.
    EXPECT_NEAR(hydraDepth(proj, float(n)), 0.0f, 1e-5);
    EXPECT_NEAR(hydraDepth(proj, float(f)), 1.0f, 1e-4);
    EXPECT_EQ(hydraDepth(proj, kInfinity), 1.0f);
    EXPECT_GT(hydraDepth(proj, 10), hydraDepth(proj, 1));
}

TEST(TranslateCamera, OrthographicAndDepthOfField) {
    Matrix4d proj{};
    proj[0] = 2.0 / 4; // width 4
    proj[5] = 2.0 / 2; // height 2
    proj[10] = -2.0 / 9;
    proj[14] = -11.0 / 9; // near 1, far 10
    proj[15] = 1;
    const Matrix4d identity{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    const CameraDesc cam = cameraFromHydra(identity, proj, 2.8f, 5, 0.05f);
    EXPECT_TRUE(cam.orthographic);
    EXPECT_NEAR(cam.screenMax.x, 2, 1e-6);
    EXPECT_NEAR(cam.screenMin.y, -1, 1e-6);
    EXPECT_NEAR(cam.nearClip, 1, 1e-5);
    EXPECT_NEAR(cam.farClip, 10, 1e-4);
    EXPECT_EQ(cam.fStop, 0); // no depth of field for orthographic cameras
}

TEST(TranslateLight, DefaultsTexturesAndDomeOrientation) {
    LightInput distant;
    distant.name = "/World/Sun";
    distant.type = LightType::Distant;
    LightResult r = translateLight(distant);
    EXPECT_FLOAT_EQ(r.light.intensity, 50000); // UsdLux's DistantLight fallback
    EXPECT_FLOAT_EQ(r.light.angleDegrees, 0.53f);

    LightInput dome;
    dome.name = "/World/Sky";
    dome.type = LightType::Dome;
    dome.params["intensity"] = 2.0f;
    dome.params["exposure"] = 1;
    dome.params["texture:file"] = AssetPath{"sky.exr", ""};
    dome.params["color"] = Vec3(1, 0.5f, 0.25f);
    dome.params["enableColorTemperature"] = true;
    dome.params["colorTemperature"] = 3000.0f;
    r = translateLight(dome);
    EXPECT_FLOAT_EQ(r.light.intensity, 2);
    EXPECT_FLOAT_EQ(r.light.exposure, 1);
    EXPECT_TRUE(r.light.enableColorTemperature);
    EXPECT_TRUE(r.light.texture.path.empty());
    EXPECT_TRUE(anyWarningHas(r.warnings, "sky.exr"));
    // UsdLux's lat-long centre (+Z) reaches the engine's centre (-Z).
    const Vec3 centre = Mat3(r.light.transform) * Vec3(0, 0, -1);
    EXPECT_NEAR(centre.z, 1, 1e-6);

    LightInput rect;
    rect.name = "/World/Key";
    rect.type = LightType::Rect;
    rect.params["width"] = 2.0f;
    rect.params["height"] = std::string("tall");
    r = translateLight(rect);
    EXPECT_FLOAT_EQ(r.light.width, 2);
    EXPECT_FLOAT_EQ(r.light.height, 1);
    EXPECT_TRUE(anyWarningHas(r.warnings, "/World/Key"));
}

// Random networks and meshes: never a crash, a throw or a NaN in the result.
TEST(TranslateFuzz, RandomInputsAreHandled) {
    Rng rng(7, 0);
    auto pick = [&](int n) { return int(rng.next() * float(n)) % n; };
    const std::vector<ParamValue> values = {std::monostate(),
                                            true,
                                            3,
                                            0.5f,
                                            std::numeric_limits<float>::quiet_NaN(),
                                            Vec2(1),
                                            Vec3(0.2f),
                                            Vec4(1),
                                            std::string("repeat"),
                                            AssetPath{"a.png", ""},
                                            AssetPath{"b.png", "/b.png"},
                                            UnsupportedValue{"GfMatrix4d"}};
    const std::vector<std::string> names = {"diffuseColor",
                                            "roughness",
                                            "normal",
                                            "file",
                                            "st",
                                            "scale",
                                            "bias",
                                            "wrapS",
                                            "varname",
                                            "in",
                                            "dermis:skin",
                                            "dermis:diffuseNormalR",
                                            "dermis:roughness",
                                            "fallback",
                                            "sourceColorSpace",
                                            "rotation"};
    const std::vector<std::string> ids = {"UsdPreviewSurface", "UsdUVTexture",
                                          "UsdPrimvarReader_float2", "UsdTransform2d", "Unknown"};
    for (int iter = 0; iter < 2000; ++iter) {
        NetworkDesc net;
        net.name = "/M";
        const int nodes = 1 + pick(5);
        for (int i = 0; i < nodes; ++i) {
            ShaderNode n;
            n.id = ids[size_t(i == 0 ? 0 : pick(int(ids.size())))];
            for (int k = pick(6); k > 0; --k)
                n.params[names[size_t(pick(int(names.size())))]] =
                    values[size_t(pick(int(values.size())))];
            for (int k = pick(4); k > 0; --k)
                n.connections[names[size_t(pick(int(names.size())))]] = {
                    "/n" + std::to_string(pick(nodes + 1)), pick(2) ? "rgb" : "r"};
            net.nodes["/n" + std::to_string(i)] = n;
        }
        net.surface = "/n0";
        const MaterialResult r = translateMaterialNetwork(net);
        EXPECT_TRUE(isFinite(r.material.diffuseColor.value));
        for (int t : {r.material.diffuseColor.texture, r.material.normal.texture,
                      r.material.roughness.texture})
            EXPECT_LT(t, int(r.textures.size()));

        MeshInput in;
        in.name = "/mesh";
        for (int k = pick(8); k > 0; --k)
            in.points.push_back(Vec3(rng.next(), rng.next(), pick(10) ? 0.0f : NAN));
        for (int k = pick(5); k > 0; --k)
            in.faceVertexCounts.push_back(pick(6) - 1);
        for (int k = pick(16); k > 0; --k)
            in.faceVertexIndices.push_back(pick(10) - 1);
        in.leftHanded = pick(2);
        in.creaseLengths = {pick(4) - 1};
        in.creaseIndices = {pick(8), pick(8)};
        const Interpolation interps[] = {Interpolation::Constant, Interpolation::Uniform,
                                         Interpolation::Vertex, Interpolation::FaceVarying,
                                         Interpolation::Instance};
        for (const char* pv : {"st", "normals", "displayColor"}) {
            PrimvarInput p;
            p.interpolation = interps[pick(5)];
            p.components = pick(5);
            for (int k = pick(20); k > 0; --k)
                p.values.push_back(rng.next());
            in.primvars[pv] = p;
        }
        const MeshResult m = translateMesh(in);
        if (m.renderable) {
            EXPECT_EQ(m.mesh.faceVertexIndices.size(), in.faceVertexIndices.size());
        }
    }
}

// The schema documents the engine's defaults: usd_schemas/schema.usda against skin_defaults.
TEST(TranslateSchema, DocumentedDefaultsAreTheEngines) {
    std::ifstream f(std::string(DERMIS_SOURCE_DIR) + "/usd_schemas/schema.usda");
    ASSERT_TRUE(f.good());
    std::stringstream ss;
    ss << f.rdbuf();
    const std::string schema = ss.str();
    auto value = [&](const std::string& input) {
        const std::regex re("float inputs:" + input + " = ([0-9.]+)");
        std::smatch m;
        return std::regex_search(schema, m, re) ? std::stof(m[1].str()) : -1.0f;
    };
    const MaterialDesc d = MaterialDesc::defaultSkin();
    EXPECT_FLOAT_EQ(value(skin::kSpecularIntensity), d.specularIntensity.value);
    EXPECT_FLOAT_EQ(value(skin::kRoughness), d.roughness.value);
    EXPECT_FLOAT_EQ(value(skin::kIor), d.ior.value);
    EXPECT_FLOAT_EQ(value(skin::kUnitsPerMm), kUsdDefaultUnitsPerMm);
    std::smatch m;
    ASSERT_TRUE(std::regex_search(schema, m,
                                  std::regex("token inputs:dermis:shadingMode = "
                                             "\"([a-z-]+)\"[^]*?allowedTokens = \\[([^\\]]*)\\]")));
    EXPECT_EQ(m[1].str(), shadingModeName(d.shadingMode));
    std::string listed = m[2].str(), expected;
    for (int i = 0; i < kShadingModeCount; ++i)
        expected += std::string(i ? ", " : "") + "\"" + shadingModeName(ShadingMode(i)) + "\"";
    EXPECT_EQ(listed, expected);
}

// A render product's framing from absurd values: clamped to the image, or no pixel at all (the
// product is then skipped), never a window outside the buffers; square pixels for an absurd
// aspect.
TEST(RenderProducts, AbsurdFramingGivesAWindowInsideTheImageOrNone) {
    const float nan = std::numeric_limits<float>::quiet_NaN(),
                inf = std::numeric_limits<float>::infinity();
    auto pixels = [](float x0, float y0, float x1, float y1) {
        return productPixels(x0, y0, x1, y1, 64, 48);
    };
    EXPECT_EQ(pixels(0, 0, 1, 1), (PixelWindow{0, 0, 64, 48}));
    EXPECT_EQ(pixels(0.5f, 0, 1, 0.5f), (PixelWindow{32, 24, 64, 48})) << "NDC is y up";
    EXPECT_EQ(pixels(-3, -1, 7, 2), (PixelWindow{0, 0, 64, 48}));
    for (const PixelWindow& w : {pixels(nan, 0, 1, 1), pixels(0, 0, 1, nan),
                                 pixels(0.8f, 0, 0.2f, 1), pixels(-inf, 0, inf, 1),
                                 pixels(0.5f, 0.5f, 0.5f, 0.5f), productPixels(0, 0, 1, 1, -5, 48)})
        EXPECT_TRUE(w.empty()) << w.x0 << " " << w.y0 << " " << w.x1 << " " << w.y1;
    for (float bad : {nan, inf, -inf, 0.0f, -2.0f, 1e9f})
        EXPECT_EQ(productPixelAspect(bad), 1.0f) << bad;
    EXPECT_EQ(productPixelAspect(2.0f), 2.0f);
}
