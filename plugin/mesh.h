// Meshes: points (authored or computed), topology with holes, subdivision
// scheme, refine level and tags, primvars, transform, visibility, material
// and instancing, translated (translate.h) into a record of the scene mirror.
// Implicit surfaces (sphere, cylinder, cone, capsule) are meshes of the
// engine's fine tessellation: as their own Rprim types (the scene-index path
// leaves them so), or recognised in the coarse meshes that UsdImaging's scene
// delegate makes of them.
#pragma once

#include "translate.h"

#include "pxr/base/gf/matrix4d.h"
#include "pxr/imaging/hd/mesh.h"
#include "pxr/pxr.h"

#include <memory>
#include <set>

PXR_NAMESPACE_OPEN_SCOPE

class HdDermisImplicitMeshes; // renderParam.h

class HdDermisMesh final : public HdMesh {
  public:
    // `implicitSurface`: the Rprim is a sphere, cylinder, cone or capsule (None: a mesh).
    explicit HdDermisMesh(SdfPath const& id,
                          dermis::hydra::ImplicitSurfaceInput::Kind implicitSurface =
                              dermis::hydra::ImplicitSurfaceInput::Kind::None);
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
    // An implicit surface's parameters as the scene delegate has them.
    dermis::hydra::ImplicitSurfaceInput
    _ReadImplicitSurface(HdSceneDelegate* delegate,
                         dermis::hydra::ImplicitSurfaceInput::Kind kind) const;

    // Reads the dirty primvars other than points and `computedNames` into _input; true when
    // one changed.
    bool _ReadPrimvars(HdSceneDelegate* delegate, HdDirtyBits bits,
                       const std::set<TfToken>& computedNames);

    const dermis::hydra::ImplicitSurfaceInput::Kind _implicitRprim; // None: a mesh Rprim
    // A mesh Rprim whose topology is UsdImaging's tessellation of this implicit surface.
    dermis::hydra::ImplicitSurfaceInput::Kind _hostTessellated =
        dermis::hydra::ImplicitSurfaceInput::Kind::None;
    dermis::hydra::MeshInput _input;
    std::shared_ptr<const dermis::hydra::MeshResult> _mesh; // a mesh's translation
    std::shared_ptr<HdDermisImplicitMeshes> _implicit;      // an implicit surface's
    uint64_t _cacheSlot;        // unique per prim object: names its BVH in the renderer's cache
    uint64_t _cacheVersion = 0; // counts translations of _mesh
    GfMatrix4d _transform{1.0};
    VtMatrix4dArray _instanceTransforms{1, GfMatrix4d(1.0)};
    bool _doubleSided = false;
    std::vector<std::string> _categories;                      // light linking (GetCategories)
    std::vector<std::vector<std::string>> _instanceCategories; // per instance (instancer's)
};

PXR_NAMESPACE_CLOSE_SCOPE
