// UsdLux lights (dome, distant, sphere, rect, disk, cylinder) as engine
// LightDescs in the scene mirror.
#pragma once

#include "render/scene.h"

#include "pxr/imaging/hd/light.h"
#include "pxr/pxr.h"

PXR_NAMESPACE_OPEN_SCOPE

class HdDermisLight final : public HdLight {
  public:
    HdDermisLight(SdfPath const& id, dermis::LightType type) : HdLight(id), _type(type) {}

    HdDirtyBits GetInitialDirtyBitsMask() const override { return AllDirty; }
    void Sync(HdSceneDelegate* sceneDelegate, HdRenderParam* renderParam,
              HdDirtyBits* dirtyBits) override;
    void Finalize(HdRenderParam* renderParam) override;

  private:
    dermis::LightType _type;
};

PXR_NAMESPACE_CLOSE_SCOPE
