#include "renderSettings.h"

#include "renderDelegate.h"

PXR_NAMESPACE_OPEN_SCOPE

void HdDermisRenderSettings::_Sync(HdSceneDelegate*, HdRenderParam*, const HdDirtyBits* dirtyBits) {
    if (!IsActive() || !(*dirtyBits & (DirtyActive | DirtyNamespacedSettings))) return;
    // Only the delegate's namespace reaches here (GetRenderSettingsNamespaces); an unchanged
    // value leaves the settings version, and so the render, alone.
    for (const auto& [key, value] : GetNamespacedSettings()) {
        const TfToken name(key);
        if (_delegate->GetRenderSetting(name) != value) _delegate->SetRenderSetting(name, value);
    }
}

PXR_NAMESPACE_CLOSE_SCOPE
