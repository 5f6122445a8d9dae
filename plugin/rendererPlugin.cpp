#include "rendererPlugin.h"

#include "renderDelegate.h"

#include "pxr/imaging/hd/rendererPluginRegistry.h"

PXR_NAMESPACE_OPEN_SCOPE

TF_REGISTRY_FUNCTION(TfType) {
    HdRendererPluginRegistry::Define<HdDermisRendererPlugin>();
}

HdRenderDelegate* HdDermisRendererPlugin::CreateRenderDelegate() {
    return new HdDermisRenderDelegate();
}

HdRenderDelegate*
HdDermisRendererPlugin::CreateRenderDelegate(HdRenderSettingsMap const& settings) {
    return new HdDermisRenderDelegate(settings);
}

void HdDermisRendererPlugin::DeleteRenderDelegate(HdRenderDelegate* renderDelegate) {
    delete renderDelegate;
}

bool HdDermisRendererPlugin::IsSupported(bool) const {
    return true;
}

PXR_NAMESPACE_CLOSE_SCOPE
