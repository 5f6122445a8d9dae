// Scene-index plugins that UsdImaging's scene-index path needs for Dermis
// (registered with loadWithRenderer "Dermis" in plugInfo.json):
//  - cubes and planes become meshes (exact ones), which the legacy
//    UsdImagingDelegate path does by itself; spheres, cylinders, cones and
//    capsules stay as they are: the delegate tessellates them finely itself
//    (plugin/mesh.h), where this scene index would give them 10 segments;
//  - material bindings: the "full" purpose falls back to allPurpose, which is
//    the only one HdSceneIndexAdapterSceneDelegate reads (Storm does the same
//    for "preview");
//  - light linking: UsdImaging only carries the lights' collections on this
//    path; the light-linking scene index turns them into the lights' lightLink
//    and shadowLink ids and the prims' categories, as the legacy delegate does.
//  - render settings: the filtering scene index marks the scene's active render
//    settings prim (scene globals) as active and keeps its dermis: settings,
//    which the renderSettings Bprim hands to the delegate (renderSettings.h).
#include "pxr/imaging/hd/materialBindingsSchema.h"
#include "pxr/imaging/hd/retainedDataSource.h"
#include "pxr/imaging/hd/sceneIndexPlugin.h"
#include "pxr/imaging/hd/sceneIndexPluginRegistry.h"
#include "pxr/imaging/hd/tokens.h"
#include "pxr/imaging/hdsi/implicitSurfaceSceneIndex.h"
#include "pxr/imaging/hdsi/lightLinkingSceneIndex.h"
#include "pxr/imaging/hdsi/materialBindingResolvingSceneIndex.h"
#include "pxr/imaging/hdsi/renderSettingsFilteringSceneIndex.h"
#include "pxr/pxr.h"

PXR_NAMESPACE_OPEN_SCOPE

namespace {
const char* const kRendererDisplayName = "Dermis";
}

class HdDermis_ImplicitSurfaceSceneIndexPlugin final : public HdSceneIndexPlugin {
  protected:
    HdSceneIndexBaseRefPtr _AppendSceneIndex(const HdSceneIndexBaseRefPtr& input,
                                             const HdContainerDataSourceHandle& args) override {
        return HdsiImplicitSurfaceSceneIndex::New(input, args);
    }
};

class HdDermis_MaterialBindingResolvingSceneIndexPlugin final : public HdSceneIndexPlugin {
  protected:
    HdSceneIndexBaseRefPtr _AppendSceneIndex(const HdSceneIndexBaseRefPtr& input,
                                             const HdContainerDataSourceHandle&) override {
        return HdsiMaterialBindingResolvingSceneIndex::New(
            input, {HdTokens->full, HdMaterialBindingsSchemaTokens->allPurpose},
            HdMaterialBindingsSchemaTokens->allPurpose);
    }
};

class HdDermis_LightLinkingSceneIndexPlugin final : public HdSceneIndexPlugin {
  protected:
    HdSceneIndexBaseRefPtr _AppendSceneIndex(const HdSceneIndexBaseRefPtr& input,
                                             const HdContainerDataSourceHandle& args) override {
        return HdsiLightLinkingSceneIndex::New(input, args);
    }
};

class HdDermis_RenderSettingsFilteringSceneIndexPlugin final : public HdSceneIndexPlugin {
  protected:
    HdSceneIndexBaseRefPtr _AppendSceneIndex(const HdSceneIndexBaseRefPtr& input,
                                             const HdContainerDataSourceHandle& args) override {
        return HdsiRenderSettingsFilteringSceneIndex::New(input, args);
    }
};

TF_REGISTRY_FUNCTION(TfType) {
    HdSceneIndexPluginRegistry::Define<HdDermis_ImplicitSurfaceSceneIndexPlugin>();
    HdSceneIndexPluginRegistry::Define<HdDermis_LightLinkingSceneIndexPlugin>();
    HdSceneIndexPluginRegistry::Define<HdDermis_MaterialBindingResolvingSceneIndexPlugin>();
    HdSceneIndexPluginRegistry::Define<HdDermis_RenderSettingsFilteringSceneIndexPlugin>();
}

TF_REGISTRY_FUNCTION(HdSceneIndexPlugin) {
    const HdDataSourceBaseHandle toMesh =
        HdRetainedTypedSampledDataSource<TfToken>::New(HdsiImplicitSurfaceSceneIndexTokens->toMesh);
    const HdContainerDataSourceHandle args = HdRetainedContainerDataSource::New(
        HdPrimTypeTokens->cube, toMesh, HdPrimTypeTokens->plane, toMesh);
    auto& registry = HdSceneIndexPluginRegistry::GetInstance();
    registry.RegisterSceneIndexForRenderer(
        kRendererDisplayName, TfToken("HdDermis_ImplicitSurfaceSceneIndexPlugin"), args, 0,
        HdSceneIndexPluginRegistry::InsertionOrderAtStart);
    registry.RegisterSceneIndexForRenderer(
        kRendererDisplayName, TfToken("HdDermis_MaterialBindingResolvingSceneIndexPlugin"), nullptr,
        0, HdSceneIndexPluginRegistry::InsertionOrderAtStart);
    // Phase 1, as hdPrman registers it: the settings prims' dermis: attributes only.
    registry.RegisterSceneIndexForRenderer(
        kRendererDisplayName, TfToken("HdDermis_RenderSettingsFilteringSceneIndexPlugin"),
        HdRetainedContainerDataSource::New(
            HdsiRenderSettingsFilteringSceneIndexTokens->namespacePrefixes,
            HdRetainedTypedSampledDataSource<VtArray<TfToken>>::New({TfToken("dermis")})),
        1, HdSceneIndexPluginRegistry::InsertionOrderAtStart);
    // Late (phase 4, as hdPrman registers it), after the prims and lights are final.
    registry.RegisterSceneIndexForRenderer(
        kRendererDisplayName, TfToken("HdDermis_LightLinkingSceneIndexPlugin"), nullptr, 4,
        HdSceneIndexPluginRegistry::InsertionOrderAtStart);
}

PXR_NAMESPACE_CLOSE_SCOPE
