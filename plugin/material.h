// Materials: HdMaterialNetworkMap -> HdMaterialNetwork2 -> the plain network
// description of translate.h -> MaterialDesc in the scene mirror. Meshes look
// materials up by path when the World is built, so a material edit restarts
// the render without re-syncing the meshes that use it.
#pragma once

#include "translate.h"

#include "pxr/imaging/hd/material.h"
#include "pxr/pxr.h"

PXR_NAMESPACE_OPEN_SCOPE

class HdDermisMaterial final : public HdMaterial {
  public:
    explicit HdDermisMaterial(SdfPath const& id) : HdMaterial(id) {}

    HdDirtyBits GetInitialDirtyBitsMask() const override { return AllDirty; }
    void Sync(HdSceneDelegate* sceneDelegate, HdRenderParam* renderParam,
              HdDirtyBits* dirtyBits) override;
    void Finalize(HdRenderParam* renderParam) override;
};

// The plain description of a network's surface (exposed for tests).
dermis::hydra::NetworkDesc HdDermisDescribeNetwork(const HdMaterialNetwork2& network,
                                                   const SdfPath& materialId);

PXR_NAMESPACE_CLOSE_SCOPE
