// The codeless DermisSkinAPI schema: registered through the build tree's
// plugin folder, applicable to shaders only, and round-tripping through USDA.
#include "plugin_test.h"

#include "pxr/base/plug/plugin.h"
#include "pxr/base/plug/registry.h"
#include "pxr/usd/sdf/layer.h"
#include "pxr/usd/usd/attribute.h"
#include "pxr/usd/usd/primDefinition.h"
#include "pxr/usd/usd/primRange.h"
#include "pxr/usd/usd/schemaRegistry.h"
#include "pxr/usd/usd/stage.h"
#include "pxr/usd/usdGeom/mesh.h"
#include "pxr/usd/usdShade/connectableAPI.h"
#include "pxr/usd/usdShade/shader.h"

PXR_NAMESPACE_USING_DIRECTIVE

namespace {

const TfToken kSkinAPI("DermisSkinAPI");

template <class T> T fallbackOf(const UsdPrimDefinition* def, const char* name) {
    T v{};
    EXPECT_TRUE(def->GetAttributeFallbackValue(TfToken(name), &v)) << name;
    return v;
}

} // namespace

TEST(Schema, PluginsAreFoundThroughOnePluginPath) {
    dermis::test::usePluginsFromBuildTree();
    PlugPluginPtr delegate = PlugRegistry::GetInstance().GetPluginWithName("hdDermis");
    ASSERT_TRUE(delegate) << "hdDermis not found under " << DERMIS_PLUGIN_DIR;
    const JsObject& types = delegate->GetMetadata()["Types"].GetJsObject();
    ASSERT_TRUE(types.count("HdDermisRendererPlugin"));
    const JsObject& info = types.at("HdDermisRendererPlugin").GetJsObject();
    EXPECT_EQ(info.at("displayName").GetString(), "Dermis");
    EXPECT_TRUE(PlugRegistry::GetInstance().GetPluginWithName("dermisSchemas"));
}

TEST(Schema, RegistryKnowsTheSkinAPIAndItsFallbacks) {
    dermis::test::usePluginsFromBuildTree();
    const UsdSchemaRegistry& reg = UsdSchemaRegistry::GetInstance();
    const UsdPrimDefinition* def = reg.FindAppliedAPIPrimDefinition(kSkinAPI);
    ASSERT_NE(def, nullptr) << "DermisSkinAPI is not registered";
    EXPECT_EQ(UsdSchemaRegistry::GetSchemaKind(kSkinAPI), UsdSchemaKind::SingleApplyAPI);
    EXPECT_FLOAT_EQ(fallbackOf<float>(def, "inputs:dermis:specularIntensity"), 0.18f);
    EXPECT_FLOAT_EQ(fallbackOf<float>(def, "inputs:dermis:roughness"), 0.3f);
    EXPECT_FLOAT_EQ(fallbackOf<float>(def, "inputs:dermis:ior"), 1.4f);
    EXPECT_FLOAT_EQ(fallbackOf<float>(def, "inputs:dermis:unitsPerMm"), 0.1f);
    EXPECT_EQ(fallbackOf<GfVec3f>(def, "inputs:dermis:diffuseNormalR"), GfVec3f(0, 0, 1));
    for (const char* n : {"inputs:dermis:diffuseNormalG", "inputs:dermis:diffuseNormalB",
                          "inputs:dermis:specularNormal", "inputs:dermis:skin"})
        EXPECT_TRUE(def->GetAttributeDefinition(TfToken(n))) << n;
    EXPECT_FALSE(def->GetDocumentation().empty());
}

TEST(Schema, AppliesToShadersOnly) {
    dermis::test::usePluginsFromBuildTree();
    UsdStageRefPtr stage = UsdStage::CreateInMemory();
    UsdShadeShader shader = UsdShadeShader::Define(stage, SdfPath("/M/S"));
    UsdGeomMesh mesh = UsdGeomMesh::Define(stage, SdfPath("/Mesh"));
    EXPECT_TRUE(shader.GetPrim().CanApplyAPI(kSkinAPI));
    std::string why;
    EXPECT_FALSE(mesh.GetPrim().CanApplyAPI(kSkinAPI, &why));
}

TEST(Schema, AuthoredAssetRoundTrips) {
    dermis::test::usePluginsFromBuildTree();
    std::string text;
    {
        UsdStageRefPtr stage = UsdStage::CreateInMemory();
        UsdShadeShader surface = UsdShadeShader::Define(stage, SdfPath("/Looks/Skin/Surface"));
        surface.CreateIdAttr(VtValue(TfToken("UsdPreviewSurface")));
        ASSERT_TRUE(surface.GetPrim().ApplyAPI(kSkinAPI));
        UsdShadeShader tex = UsdShadeShader::Define(stage, SdfPath("/Looks/Skin/R"));
        tex.CreateIdAttr(VtValue(TfToken("UsdUVTexture")));
        UsdShadeOutput rgb = tex.CreateOutput(TfToken("rgb"), SdfValueTypeNames->Float3);
        // The API's own property: no type has to be given, the schema knows it.
        UsdAttribute rough = surface.GetPrim().GetAttribute(TfToken("inputs:dermis:roughness"));
        ASSERT_TRUE(rough) << "the applied API does not provide inputs:dermis:roughness";
        EXPECT_EQ(rough.GetTypeName(), SdfValueTypeNames->Float);
        rough.Set(0.35f);
        UsdShadeInput normalR = surface.GetInput(TfToken("dermis:diffuseNormalR"));
        ASSERT_TRUE(normalR);
        ASSERT_TRUE(normalR.ConnectToSource(rgb));
        ASSERT_TRUE(stage->GetRootLayer()->ExportToString(&text));
    }
    SdfLayerRefPtr layer = SdfLayer::CreateAnonymous(".usda");
    ASSERT_TRUE(layer->ImportFromString(text));
    UsdStageRefPtr back = UsdStage::Open(layer);
    UsdPrim surface = back->GetPrimAtPath(SdfPath("/Looks/Skin/Surface"));
    ASSERT_TRUE(surface);
    EXPECT_TRUE(surface.HasAPI(kSkinAPI));
    float rough = 0, spec = 0;
    surface.GetAttribute(TfToken("inputs:dermis:roughness")).Get(&rough);
    surface.GetAttribute(TfToken("inputs:dermis:specularIntensity")).Get(&spec); // the fallback
    EXPECT_FLOAT_EQ(rough, 0.35f);
    EXPECT_FLOAT_EQ(spec, 0.18f);
    UsdShadeInput normalR = UsdShadeShader(surface).GetInput(TfToken("dermis:diffuseNormalR"));
    UsdShadeConnectableAPI source;
    TfToken sourceName;
    UsdShadeAttributeType sourceType;
    ASSERT_TRUE(normalR.GetConnectedSource(&source, &sourceName, &sourceType));
    EXPECT_EQ(source.GetPath(), SdfPath("/Looks/Skin/R"));
    EXPECT_EQ(sourceName, TfToken("rgb"));
}

TEST(Schema, ExampleAssetUsesTheAPI) {
    dermis::test::usePluginsFromBuildTree();
    UsdStageRefPtr stage = UsdStage::Open(std::string(DERMIS_EXAMPLES_DIR) + "/skin_patch.usda");
    ASSERT_TRUE(stage);
    int shaders = 0;
    for (const UsdPrim& p : stage->Traverse())
        if (p.HasAPI(kSkinAPI)) {
            ++shaders;
            for (const char* c : {"dermis:diffuseNormalR", "dermis:diffuseNormalG",
                                  "dermis:diffuseNormalB", "dermis:specularNormal"})
                EXPECT_TRUE(UsdShadeShader(p).GetInput(TfToken(c)).HasConnectedSource()) << c;
        }
    EXPECT_EQ(shaders, 1);
}
