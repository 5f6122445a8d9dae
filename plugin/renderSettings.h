// UsdRender's settings prim as Hydra's renderSettings Bprim: when it is the scene's active one
// (hosts on the scene-index path set it, usdview from the stage's renderSettingsPrimPath), its
// dermis: attributes become the delegate's render settings, each time they change. A host's own
// SetRenderSetting after that still wins (the last one set is the one used); the settings stay
// when the prim stops being active.
#pragma once

#include "pxr/imaging/hd/renderSettings.h"
#include "pxr/pxr.h"

PXR_NAMESPACE_OPEN_SCOPE

class HdDermisRenderDelegate;

class HdDermisRenderSettings final : public HdRenderSettings {
  public:
    HdDermisRenderSettings(SdfPath const& id, HdDermisRenderDelegate* delegate)
        : HdRenderSettings(id), _delegate(delegate) {}

  protected:
    void _Sync(HdSceneDelegate* sceneDelegate, HdRenderParam* renderParam,
               const HdDirtyBits* dirtyBits) override;

  private:
    HdDermisRenderDelegate* _delegate;
};

PXR_NAMESPACE_CLOSE_SCOPE
