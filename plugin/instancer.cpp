#include "instancer.h"

#include "pxr/base/gf/matrix4d.h"
#include "pxr/base/gf/quatd.h"
#include "pxr/base/gf/quatf.h"
#include "pxr/base/gf/quath.h"
#include "pxr/base/gf/rotation.h"
#include "pxr/base/gf/vec3f.h"
#include "pxr/base/gf/vec4f.h"
#include "pxr/base/tf/diagnostic.h"
#include "pxr/base/vt/types.h"
#include "pxr/imaging/hd/changeTracker.h"
#include "pxr/imaging/hd/renderIndex.h"
#include "pxr/imaging/hd/sceneDelegate.h"
#include "pxr/imaging/hd/tokens.h"

PXR_NAMESPACE_OPEN_SCOPE

namespace {

// Instance rotations arrive as GfQuath by default (GfQuatf/d possible);
// GfVec4f data is taken as (real, i, j, k), the old Hydra convention.
bool _Rotation(const VtValue& v, size_t i, GfQuatd* q) {
    if (v.IsHolding<VtQuathArray>()) {
        const auto& a = v.UncheckedGet<VtQuathArray>();
        if (i >= a.size()) return false;
        *q = GfQuatd(a[i].GetReal(), GfVec3d(a[i].GetImaginary()));
    } else if (v.IsHolding<VtQuatfArray>()) {
        const auto& a = v.UncheckedGet<VtQuatfArray>();
        if (i >= a.size()) return false;
        *q = GfQuatd(a[i].GetReal(), GfVec3d(a[i].GetImaginary()));
    } else if (v.IsHolding<VtQuatdArray>()) {
        const auto& a = v.UncheckedGet<VtQuatdArray>();
        if (i >= a.size()) return false;
        *q = a[i];
    } else if (v.IsHolding<VtVec4fArray>()) {
        const auto& a = v.UncheckedGet<VtVec4fArray>();
        if (i >= a.size()) return false;
        *q = GfQuatd(a[i][0], a[i][1], a[i][2], a[i][3]);
    } else {
        return false;
    }
    return true;
}

// This level's per-instance values under each instance of the parent instancer: entry p * N + n
// (parent instance p, instance n) is join(own[n], parents[p]).
template <class Array, class Join>
Array _UnderParents(const Array& own, const Array& parents, Join join) {
    Array out(parents.size() * own.size());
    for (size_t p = 0; p < parents.size(); ++p)
        for (size_t n = 0; n < own.size(); ++n)
            out[p * own.size() + n] = join(own[n], parents[p]);
    return out;
}

template <class T> const T* _Element(const VtValue& v, size_t i) {
    if (!v.IsHolding<VtArray<T>>()) return nullptr;
    const auto& a = v.UncheckedGet<VtArray<T>>();
    return i < a.size() ? &a[i] : nullptr;
}

} // namespace

void HdDermisInstancer::Sync(HdSceneDelegate* delegate, HdRenderParam*, HdDirtyBits* dirtyBits) {
    _UpdateInstancer(delegate, dirtyBits);
    const SdfPath& id = GetId();
    if (!HdChangeTracker::IsAnyPrimvarDirty(*dirtyBits, id)) return;
    for (const HdPrimvarDescriptor& pv :
         delegate->GetPrimvarDescriptors(id, HdInterpolationInstance))
        if (HdChangeTracker::IsPrimvarDirty(*dirtyBits, id, pv.name))
            _primvars[pv.name] = delegate->Get(id, pv.name);
}

VtMatrix4dArray HdDermisInstancer::ComputeInstanceTransforms(SdfPath const& prototypeId) {
    // Per instance: instanceTransform * scale * rotate * translate * instancerTransform
    // (row vectors: the first factor applies first).
    const GfMatrix4d instancerXf = GetDelegate()->GetInstancerTransform(GetId());
    const VtIntArray indices = GetDelegate()->GetInstanceIndices(GetId(), prototypeId);
    auto find = [&](const TfToken& name) -> const VtValue* {
        auto it = _primvars.find(name);
        return it == _primvars.end() ? nullptr : &it->second;
    };
    const VtValue* translations = find(HdInstancerTokens->instanceTranslations);
    const VtValue* rotations = find(HdInstancerTokens->instanceRotations);
    const VtValue* scales = find(HdInstancerTokens->instanceScales);
    const VtValue* matrices = find(HdInstancerTokens->instanceTransforms);

    VtMatrix4dArray xfs(indices.size());
    for (size_t k = 0; k < indices.size(); ++k) {
        const size_t i = size_t(std::max(indices[k], 0));
        GfMatrix4d xf = instancerXf;
        if (translations) {
            if (const GfVec3f* t = _Element<GfVec3f>(*translations, i))
                xf = GfMatrix4d(1).SetTranslate(GfVec3d(*t)) * xf;
        }
        GfQuatd q;
        if (rotations && _Rotation(*rotations, i, &q)) xf = GfMatrix4d(1).SetRotate(q) * xf;
        if (scales) {
            if (const GfVec3f* s = _Element<GfVec3f>(*scales, i))
                xf = GfMatrix4d(1).SetScale(GfVec3d(*s)) * xf;
        }
        if (matrices) {
            if (const GfMatrix4d* m = _Element<GfMatrix4d>(*matrices, i)) xf = *m * xf;
        }
        xfs[k] = xf;
    }
    HdDermisInstancer* parent = _Parent();
    if (!parent) return xfs;
    return _UnderParents(xfs, parent->ComputeInstanceTransforms(GetId()),
                         [](const GfMatrix4d& own, const GfMatrix4d& up) { return own * up; });
}

HdDermisInstancer* HdDermisInstancer::_Parent() const {
    if (GetParentId().IsEmpty()) return nullptr;
    auto* parent = dynamic_cast<HdDermisInstancer*>(
        GetDelegate()->GetRenderIndex().GetInstancer(GetParentId()));
    TF_VERIFY(parent);
    return parent;
}

std::vector<std::vector<std::string>>
HdDermisInstancer::ComputeInstanceCategories(SdfPath const& prototypeId) {
    const std::vector<VtArray<TfToken>> byInstance = GetDelegate()->GetInstanceCategories(GetId());
    const VtIntArray indices = GetDelegate()->GetInstanceIndices(GetId(), prototypeId);
    std::vector<std::vector<std::string>> own(indices.size());
    for (size_t k = 0; k < indices.size(); ++k) {
        const size_t i = size_t(std::max(indices[k], 0));
        if (i < byInstance.size())
            for (const TfToken& c : byInstance[i])
                own[k].push_back(c.GetString());
    }
    HdDermisInstancer* parent = _Parent();
    if (!parent) return own;
    using Categories = std::vector<std::string>;
    return _UnderParents(own, parent->ComputeInstanceCategories(GetId()),
                         [](const Categories& mine, Categories up) {
                             up.insert(up.end(), mine.begin(), mine.end());
                             return up;
                         });
}

PXR_NAMESPACE_CLOSE_SCOPE
