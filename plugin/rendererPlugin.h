// The entry point USD's Plug system loads: registered in plugInfo.json as
// HdDermisRendererPlugin (bases HdRendererPlugin, displayName "Dermis").
#pragma once

#include "pxr/imaging/hd/rendererPlugin.h"
#include "pxr/pxr.h"

PXR_NAMESPACE_OPEN_SCOPE

class HdDermisRendererPlugin final : public HdRendererPlugin {
  public:
    HdDermisRendererPlugin() = default;
    ~HdDermisRendererPlugin() override = default;

    HdRenderDelegate* CreateRenderDelegate() override;
    HdRenderDelegate* CreateRenderDelegate(HdRenderSettingsMap const& settings) override;
    void DeleteRenderDelegate(HdRenderDelegate* renderDelegate) override;
    // A CPU renderer: supported with or without a GPU (usdrecord --disableGpu).
    bool IsSupported(bool gpuEnabled = true) const override;
};

PXR_NAMESPACE_CLOSE_SCOPE
