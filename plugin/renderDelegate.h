// The Dermis render delegate: creates the Dermis prims, owns the render thread,
// the render param (scene mirror) and the renderer that drives the engine.
#pragma once

#include "renderParam.h"
#include "renderer.h"

#include "pxr/base/tf/staticTokens.h"
#include "pxr/imaging/hd/renderDelegate.h"
#include "pxr/imaging/hd/renderThread.h"
#include "pxr/imaging/hd/resourceRegistry.h"
#include "pxr/pxr.h"

#include <future>
#include <memory>

PXR_NAMESPACE_OPEN_SCOPE

#define HDDERMIS_RENDER_SETTINGS_TOKENS                                                            \
    ((spp, "dermis:spp"))((maxDepth, "dermis:maxDepth"))((shadingMode, "dermis:shadingMode"))(     \
        (normalMapChoice, "dermis:normalMapChoice"))((seed, "dermis:seed"))(                       \
        (threads, "dermis:threads"))((metersPerUnit, "dermis:metersPerUnit"))

TF_DECLARE_PUBLIC_TOKENS(HdDermisRenderSettingsTokens, HDDERMIS_RENDER_SETTINGS_TOKENS);

class HdDermisRenderDelegate final : public HdRenderDelegate {
  public:
    HdDermisRenderDelegate();
    explicit HdDermisRenderDelegate(HdRenderSettingsMap const& settings);
    ~HdDermisRenderDelegate() override;

    const TfTokenVector& GetSupportedRprimTypes() const override;
    const TfTokenVector& GetSupportedSprimTypes() const override;
    const TfTokenVector& GetSupportedBprimTypes() const override;
    HdRenderParam* GetRenderParam() const override { return _param.get(); }
    HdResourceRegistrySharedPtr GetResourceRegistry() const override;

    void SetRenderSetting(TfToken const& key, VtValue const& value) override;
    HdRenderSettingDescriptorList GetRenderSettingDescriptors() const override;
    // A UsdRender settings prim's attributes in these namespaces are render settings
    // (renderSettings.h).
    TfTokenVector GetRenderSettingsNamespaces() const override;
    VtDictionary GetRenderStats() const override;
    HdAovDescriptor GetDefaultAovDescriptor(TfToken const& name) const override;
    TfToken GetMaterialBindingPurpose() const override;

    bool IsPauseSupported() const override { return true; }
    bool IsPaused() const override { return _paused; }
    bool Pause() override;
    bool Resume() override;
    bool IsStopSupported() const override { return true; }
    bool IsStopped() const override { return _stopped; }
    bool Stop(bool blocking = true) override;
    bool Restart() override;

    HdRenderPassSharedPtr CreateRenderPass(HdRenderIndex* index,
                                           HdRprimCollection const& collection) override;
    HdInstancer* CreateInstancer(HdSceneDelegate* delegate, SdfPath const& id) override;
    void DestroyInstancer(HdInstancer* instancer) override;
    HdRprim* CreateRprim(TfToken const& typeId, SdfPath const& rprimId) override;
    void DestroyRprim(HdRprim* rprim) override;
    HdSprim* CreateSprim(TfToken const& typeId, SdfPath const& sprimId) override;
    HdSprim* CreateFallbackSprim(TfToken const& typeId) override;
    void DestroySprim(HdSprim* sprim) override;
    HdBprim* CreateBprim(TfToken const& typeId, SdfPath const& bprimId) override;
    HdBprim* CreateFallbackBprim(TfToken const& typeId) override;
    void DestroyBprim(HdBprim* bprim) override;
    void CommitResources(HdChangeTracker* tracker) override;

    // For the render pass.
    HdDermisRenderParam* GetDermisRenderParam() const { return _param.get(); }
    HdDermisRenderer* GetRenderer() const { return _renderer.get(); }
    HdRenderThread* GetRenderThread() { return &_renderThread; }
    // The engine settings of the current render settings map.
    void ReadSettings(dermis::RenderSettings* settings, HdDermisSceneOptions* scene) const;

  private:
    void _Initialize();
    // A setting's value, or its descriptor's default (the one place defaults are written).
    template <class T> T _Setting(const TfToken& key) const;

    HdRenderSettingDescriptorList _settingDescriptors;
    HdResourceRegistrySharedPtr _resourceRegistry; // shared by the live delegates
    HdRenderThread _renderThread;
    std::unique_ptr<HdDermisRenderParam> _param;
    std::unique_ptr<HdDermisRenderer> _renderer;
    bool _paused = false, _stopped = false;
    // The preview surface's specular albedo table (once per process), built while the host
    // populates and syncs the scene instead of inside the first World build.
    std::future<void> _tables;
};

PXR_NAMESPACE_CLOSE_SCOPE
