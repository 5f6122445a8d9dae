// Meshes: points (authored or computed), topology with holes, subdivision
// scheme, refine level and tags, primvars, transform, visibility, material
// and instancing, translated (translate.h) into a record of the scene mirror.
#pragma once

#include "translate.h"

#include "pxr/base/gf/matrix4d.h"
#include "pxr/imaging/hd/mesh.h"
#include "pxr/pxr.h"

#include <memory>

PXR_NAMESPACE_OPEN_SCOPE

class HdDermisMesh final : public HdMesh {
  public:
    explicit HdDermisMesh(SdfPath const& id);
    ~HdDermisMesh() override = default;

    HdDirtyBits GetInitialDirtyBitsMask() const override;
    void Sync(HdSceneDelegate* sceneDelegate, HdRenderParam* renderParam, HdDirtyBits* dirtyBits,
              TfToken const& reprToken) override;
    void Finalize(HdRenderParam* renderParam) override;

  protected:
    HdDirtyBits _PropagateDirtyBits(HdDirtyBits bits) const override { return bits; }
    void _InitRepr(TfToken const& reprToken, HdDirtyBits* dirtyBits) override;

  private:
    bool _ReadGeometry(HdSceneDelegate* delegate, HdDirtyBits bits);

    dermis::hydra::MeshInput _input;
    std::shared_ptr<const dermis::hydra::MeshResult> _mesh;
    uint64_t _cacheSlot;        // unique per prim object: names its BVH in the renderer's cache
    uint64_t _cacheVersion = 0; // counts translations of _mesh
    GfMatrix4d _transform{1.0};
    VtMatrix4dArray _instanceTransforms{1, GfMatrix4d(1.0)};
    bool _doubleSided = false;
    std::vector<std::string> _categories; // light linking (GetCategories)
};

PXR_NAMESPACE_CLOSE_SCOPE
