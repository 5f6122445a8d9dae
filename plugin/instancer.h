// Point instancers (and native instancing, which reaches Hydra the same way):
// caches the instance-rate primvars and composes per-instance transforms,
// nested instancers included.
#pragma once

#include "pxr/base/tf/hashmap.h"
#include "pxr/base/vt/array.h"
#include "pxr/base/vt/value.h"
#include "pxr/imaging/hd/instancer.h"
#include "pxr/pxr.h"

#include <map>
#include <string>
#include <vector>

PXR_NAMESPACE_OPEN_SCOPE

class HdDermisInstancer final : public HdInstancer {
  public:
    HdDermisInstancer(HdSceneDelegate* delegate, SdfPath const& id) : HdInstancer(delegate, id) {}

    void Sync(HdSceneDelegate* sceneDelegate, HdRenderParam* renderParam,
              HdDirtyBits* dirtyBits) override;

    // Object-to-world transforms (row vectors, local first) of every instance
    // of `prototypeId`, flattened over nesting levels: for a parent with P
    // instances and this level with N, entry p * N + n.
    VtMatrix4dArray ComputeInstanceTransforms(SdfPath const& prototypeId);
    // The light-linking categories of each of those instances (the scene delegate's
    // GetInstanceCategories at each level, a parent instance's passed on to its children), in
    // the same order.
    std::vector<std::vector<std::string>> ComputeInstanceCategories(SdfPath const& prototypeId);

  private:
    // The instancer this one's instances are nested in, or null.
    HdDermisInstancer* _Parent() const;

    std::map<TfToken, VtValue> _primvars;
};

PXR_NAMESPACE_CLOSE_SCOPE
