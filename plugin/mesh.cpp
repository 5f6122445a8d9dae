#include "mesh.h"

#include "convert.h"
#include "instancer.h"
#include "renderParam.h"

#include "pxr/imaging/geomUtil/capsuleMeshGenerator.h"
#include "pxr/imaging/geomUtil/coneMeshGenerator.h"
#include "pxr/imaging/geomUtil/cylinderMeshGenerator.h"
#include "pxr/imaging/geomUtil/sphereMeshGenerator.h"
#include "pxr/imaging/hd/extComputationUtils.h"
#include "pxr/imaging/hd/meshTopology.h"
#include "pxr/imaging/hd/renderIndex.h"
#include "pxr/imaging/hd/sceneDelegate.h"
#include "pxr/imaging/hd/tokens.h"
#include "pxr/imaging/pxOsd/subdivTags.h"
#include "pxr/imaging/pxOsd/tokens.h"

#include <algorithm>
#include <atomic>
#include <set>

PXR_NAMESPACE_OPEN_SCOPE

namespace {

using ImplicitKind = dermis::hydra::ImplicitSurfaceInput::Kind;

TF_DEFINE_PRIVATE_TOKENS(_implicitTokens, (radius)(radiusTop)(radiusBottom)(height)(axis));

// UsdImaging's scene delegate hands implicit surfaces to every renderer as meshes of GeomUtil's
// coarse tessellation (UsdImagingSphereAdapter and its siblings: 10 segments around the axis, 10
// rings on a sphere, 4 on a capsule's cap). A mesh of exactly such a topology is one of them when
// its prim also has the shape's radius (checked by the caller).
ImplicitKind _HostTessellatedImplicitSurface(const HdMeshTopology& topology) {
    static const std::pair<PxOsdMeshTopology, ImplicitKind> shapes[] = {
        {GeomUtilSphereMeshGenerator::GenerateTopology(10, 10), ImplicitKind::Sphere},
        {GeomUtilCylinderMeshGenerator::GenerateTopology(10), ImplicitKind::Cylinder},
        {GeomUtilConeMeshGenerator::GenerateTopology(10), ImplicitKind::Cone},
        {GeomUtilCapsuleMeshGenerator::GenerateTopology(10, 4), ImplicitKind::Capsule}};
    for (const auto& [shape, kind] : shapes)
        if (topology.GetFaceVertexCounts() == shape.GetFaceVertexCounts() &&
            topology.GetFaceVertexIndices() == shape.GetFaceVertexIndices() &&
            topology.GetOrientation() == shape.GetOrientation())
            return kind;
    return ImplicitKind::None;
}

std::vector<int> _Ints(const VtIntArray& a) {
    return std::vector<int>(a.begin(), a.end());
}
std::vector<float> _Floats(const VtFloatArray& a) {
    return std::vector<float>(a.begin(), a.end());
}

} // namespace

HdDermisMesh::HdDermisMesh(SdfPath const& id, ImplicitKind implicitSurface)
    : HdMesh(id), _implicitRprim(implicitSurface) {
    static std::atomic<uint64_t> next{1};
    _cacheSlot = next++;
}

HdDirtyBits HdDermisMesh::GetInitialDirtyBitsMask() const {
    return HdChangeTracker::Clean | HdChangeTracker::InitRepr | HdChangeTracker::DirtyPoints |
           HdChangeTracker::DirtyTopology | HdChangeTracker::DirtyTransform |
           HdChangeTracker::DirtyVisibility | HdChangeTracker::DirtyCullStyle |
           HdChangeTracker::DirtyDoubleSided | HdChangeTracker::DirtyDisplayStyle |
           HdChangeTracker::DirtySubdivTags | HdChangeTracker::DirtyPrimvar |
           HdChangeTracker::DirtyNormals | HdChangeTracker::DirtyInstancer |
           HdChangeTracker::DirtyInstanceIndex | HdChangeTracker::DirtyMaterialId |
           HdChangeTracker::DirtyCategories;
}

void HdDermisMesh::_InitRepr(TfToken const& reprToken, HdDirtyBits*) {
    // Dermis draws no repr of its own; Hydra only needs the entry to exist.
    auto it = std::find_if(_reprs.begin(), _reprs.end(), _ReprComparator(reprToken));
    if (it == _reprs.end()) _reprs.emplace_back(reprToken, HdReprSharedPtr());
}

dermis::hydra::ImplicitSurfaceInput HdDermisMesh::_ReadImplicitSurface(HdSceneDelegate* delegate,
                                                                       ImplicitKind kind) const {
    const SdfPath& id = GetId();
    dermis::hydra::ImplicitSurfaceInput shape;
    shape.kind = kind;
    auto length = [&](const TfToken& name) -> std::optional<double> {
        const VtValue v = delegate->Get(id, name);
        if (v.IsHolding<double>()) return v.UncheckedGet<double>();
        if (v.IsHolding<float>()) return double(v.UncheckedGet<float>());
        if (!v.IsEmpty())
            TF_WARN("Dermis: implicit surface '%s': %s is %s, not double; the schema's fallback "
                    "is used",
                    id.GetText(), name.GetText(), v.GetTypeName().c_str());
        return std::nullopt;
    };
    shape.radius = length(_implicitTokens->radius);
    shape.radiusTop = length(_implicitTokens->radiusTop);
    shape.radiusBottom = length(_implicitTokens->radiusBottom);
    shape.height = length(_implicitTokens->height);
    const VtValue axis = delegate->Get(id, _implicitTokens->axis);
    if (axis.IsHolding<TfToken>())
        shape.axis = axis.UncheckedGet<TfToken>().GetString();
    else if (axis.IsHolding<std::string>())
        shape.axis = axis.UncheckedGet<std::string>();
    return shape;
}

// Reads what is dirty into _input. Returns true when the mesh must be translated again.
bool HdDermisMesh::_ReadGeometry(HdSceneDelegate* delegate, HdDirtyBits bits) {
    const SdfPath& id = GetId();
    bool changed = false;
    auto setImplicitSurface = [&](dermis::hydra::ImplicitSurfaceInput shape) {
        changed |= shape != _input.implicitSurface;
        _input.implicitSurface = std::move(shape);
    };
    if (_implicitRprim != ImplicitKind::None) {
        if (bits & (HdChangeTracker::DirtyPoints | HdChangeTracker::DirtyPrimvar))
            setImplicitSurface(_ReadImplicitSurface(delegate, _implicitRprim));
        return _ReadPrimvars(delegate, bits, {}) || changed;
    }
    auto setPoints = [&](const VtValue& v) {
        const dermis::hydra::PrimvarInput p = HdDermis::ToPrimvar(v, HdInterpolationVertex);
        std::vector<dermis::Vec3> points;
        if (p.components == 3) {
            points.resize(p.values.size() / 3);
            for (size_t i = 0; i < points.size(); ++i)
                points[i] = dermis::Vec3(p.values[3 * i], p.values[3 * i + 1], p.values[3 * i + 2]);
        } else if (!v.IsEmpty()) {
            TF_WARN("Dermis: mesh '%s': points are %s, not point3f[]; not rendered", id.GetText(),
                    v.GetTypeName().c_str());
        }
        // Material edits dirty the points too: only new values count as a change.
        if (points != _input.points || !_mesh) {
            _input.points = std::move(points);
            changed = true;
        }
    };

    // Computed primvars (UsdSkel points, ...), then authored ones.
    HdExtComputationPrimvarDescriptorVector computed;
    std::set<TfToken> computedNames;
    for (size_t i = 0; i < HdInterpolationCount; ++i)
        for (const auto& pv :
             delegate->GetExtComputationPrimvarDescriptors(id, HdInterpolation(i))) {
            computedNames.insert(pv.name);
            if (HdChangeTracker::IsPrimvarDirty(bits, id, pv.name)) computed.push_back(pv);
        }
    if (!computed.empty()) {
        const HdExtComputationUtils::ValueStore values =
            HdExtComputationUtils::GetComputedPrimvarValues(computed, delegate);
        for (const auto& pv : computed) {
            auto it = values.find(pv.name);
            if (it == values.end()) continue;
            if (pv.name == HdTokens->points)
                setPoints(it->second);
            else
                _input.primvars[pv.name.GetString()] =
                    HdDermis::ToPrimvar(it->second, pv.interpolation);
            changed = true;
        }
    }
    if (HdChangeTracker::IsPrimvarDirty(bits, id, HdTokens->points) &&
        !computedNames.count(HdTokens->points))
        setPoints(GetPoints(delegate));

    if (HdChangeTracker::IsTopologyDirty(bits, id)) {
        const HdMeshTopology topo = GetMeshTopology(delegate);
        _input.faceVertexCounts = _Ints(topo.GetFaceVertexCounts());
        _input.faceVertexIndices = _Ints(topo.GetFaceVertexIndices());
        _input.holeIndices = _Ints(topo.GetHoleIndices());
        _input.leftHanded = topo.GetOrientation() == HdTokens->leftHanded;
        _input.scheme = topo.GetScheme().GetString();
        // Per-face materials (subsets without a material are dropped by both Hydra paths).
        _input.subsets.clear();
        for (const HdGeomSubset& s : topo.GetGeomSubsets())
            if (s.type == HdGeomSubset::TypeFaceSet)
                _input.subsets.push_back(
                    {s.id.GetString(), s.materialId.GetString(), _Ints(s.indices)});
        _input.invisibleFaces = _Ints(topo.GetInvisibleFaces());
        _hostTessellated = _HostTessellatedImplicitSurface(topo);
        changed = true;
    }
    // An implicit surface as UsdImaging's coarse mesh: its shape's parameters replace it (a
    // radius edit dirties the points). A mesh without the shape's radius is only a mesh.
    if (HdChangeTracker::IsTopologyDirty(bits, id) || (bits & HdChangeTracker::DirtyPoints)) {
        dermis::hydra::ImplicitSurfaceInput shape;
        if (_hostTessellated != ImplicitKind::None) {
            shape = _ReadImplicitSurface(delegate, _hostTessellated);
            if (!shape.radius && !shape.radiusBottom) shape = {};
        }
        setImplicitSurface(std::move(shape));
    }
    if (HdChangeTracker::IsSubdivTagsDirty(bits, id)) {
        const PxOsdSubdivTags tags = GetSubdivTags(delegate);
        _input.creaseIndices = _Ints(tags.GetCreaseIndices());
        _input.creaseLengths = _Ints(tags.GetCreaseLengths());
        _input.creaseSharpnesses = _Floats(tags.GetCreaseWeights());
        _input.cornerIndices = _Ints(tags.GetCornerIndices());
        _input.cornerSharpnesses = _Floats(tags.GetCornerWeights());
        _input.vertexInterpolationRule = tags.GetVertexInterpolationRule().GetString();
        _input.faceVaryingInterpolationRule = tags.GetFaceVaryingInterpolationRule().GetString();
        changed = true;
    }
    if (HdChangeTracker::IsDisplayStyleDirty(bits, id)) {
        _input.refineLevel = GetDisplayStyle(delegate).refineLevel;
        changed = true;
    }
    return _ReadPrimvars(delegate, bits, computedNames) || changed;
}

// Reads the dirty primvars other than points and computed ones into _input. Returns true when
// one changed.
bool HdDermisMesh::_ReadPrimvars(HdSceneDelegate* delegate, HdDirtyBits bits,
                                 const std::set<TfToken>& computedNames) {
    const SdfPath& id = GetId();
    bool changed = false;
    if (HdChangeTracker::IsAnyPrimvarDirty(bits, id)) {
        std::set<std::string> present;
        for (size_t i = 0; i < HdInterpolationCount; ++i) {
            const HdInterpolation interp = HdInterpolation(i);
            for (const HdPrimvarDescriptor& pv : GetPrimvarDescriptors(delegate, interp)) {
                if (pv.name == HdTokens->points || computedNames.count(pv.name)) continue;
                present.insert(pv.name.GetString());
                if (HdChangeTracker::IsPrimvarDirty(bits, id, pv.name)) {
                    // Hydra dirties primvars on material edits too: only a new value counts.
                    dermis::hydra::PrimvarInput value =
                        HdDermis::ToPrimvar(GetPrimvar(delegate, pv.name), interp);
                    auto it = _input.primvars.find(pv.name.GetString());
                    if (it == _input.primvars.end() || it->second != value) {
                        _input.primvars[pv.name.GetString()] = std::move(value);
                        changed = true;
                    }
                }
            }
        }
        for (auto it = _input.primvars.begin(); it != _input.primvars.end();) {
            const bool keep = present.count(it->first) || computedNames.count(TfToken(it->first));
            if (!keep) changed = true;
            it = keep ? std::next(it) : _input.primvars.erase(it);
        }
    }
    return changed;
}

void HdDermisMesh::Sync(HdSceneDelegate* delegate, HdRenderParam* renderParam,
                        HdDirtyBits* dirtyBits, TfToken const&) {
    const SdfPath& id = GetId();
    const HdDirtyBits bits = *dirtyBits;
    _input.name = id.GetString();
    const bool geometry = _ReadGeometry(delegate, bits);
    if (geometry || (!_mesh && !_implicit)) {
        if (_input.implicitSurface.kind != dermis::hydra::ImplicitSurfaceInput::Kind::None) {
            // Tessellated by the render, for its camera (HdDermisImplicitMeshes).
            _implicit = std::make_shared<HdDermisImplicitMeshes>(_input);
            _mesh = nullptr;
        } else {
            auto mesh =
                std::make_shared<dermis::hydra::MeshResult>(dermis::hydra::translateMesh(_input));
            HdDermis::Warn(mesh->warnings);
            _mesh = std::move(mesh);
            _implicit = nullptr;
        }
        ++_cacheVersion;
    }
    if (HdChangeTracker::IsTransformDirty(bits, id)) _transform = delegate->GetTransform(id);
    if (HdChangeTracker::IsVisibilityDirty(bits, id)) _UpdateVisibility(delegate, dirtyBits);
    if (HdChangeTracker::IsDoubleSidedDirty(bits, id)) _doubleSided = IsDoubleSided(delegate);
    if (bits & HdChangeTracker::DirtyMaterialId) SetMaterialId(delegate->GetMaterialId(id));
    if (bits & HdChangeTracker::DirtyCategories) {
        _categories.clear();
        for (const TfToken& c : delegate->GetCategories(id))
            _categories.push_back(c.GetString());
    }

    _UpdateInstancer(delegate, dirtyBits);
    HdInstancer::_SyncInstancerAndParents(delegate->GetRenderIndex(), GetInstancerId());
    if (HdChangeTracker::IsInstancerDirty(bits, id) ||
        HdChangeTracker::IsInstanceIndexDirty(bits, id) ||
        HdChangeTracker::IsTransformDirty(bits, id) || (bits & HdChangeTracker::DirtyCategories)) {
        _instanceTransforms = VtMatrix4dArray(1, GfMatrix4d(1.0));
        _instanceCategories.clear();
        if (!GetInstancerId().IsEmpty()) {
            auto* instancer = dynamic_cast<HdDermisInstancer*>(
                delegate->GetRenderIndex().GetInstancer(GetInstancerId()));
            if (instancer) {
                _instanceTransforms = instancer->ComputeInstanceTransforms(id);
                _instanceCategories = instancer->ComputeInstanceCategories(id);
            }
        }
    }

    if (bits & HdChangeTracker::AllSceneDirtyBits) {
        HdDermisMeshRecord rec;
        rec.mesh = _mesh;
        rec.implicit = _implicit;
        rec.cacheSlot = _cacheSlot;
        rec.cacheVersion = _cacheVersion;
        rec.primId = uint32_t(std::max(GetPrimId(), 0));
        rec.material = GetMaterialId();
        rec.renderTag = GetRenderTag();
        rec.visible = IsVisible();
        rec.doubleSided = _doubleSided;
        rec.categories = _categories;
        rec.instanceCategories = _instanceCategories;
        rec.transforms.reserve(_instanceTransforms.size());
        for (const GfMatrix4d& inst :
             _instanceTransforms) // row vectors: the prim's own transform first
            rec.transforms.push_back(dermis::hydra::toMat4(HdDermis::ToMatrix(_transform * inst)));
        static_cast<HdDermisRenderParam*>(renderParam)->EditScene([&](HdDermisSceneMirror& scene) {
            scene.meshes[id] = std::move(rec);
        });
    }
    *dirtyBits &= ~HdChangeTracker::AllSceneDirtyBits;
}

void HdDermisMesh::Finalize(HdRenderParam* renderParam) {
    static_cast<HdDermisRenderParam*>(renderParam)->EditScene([&](HdDermisSceneMirror& scene) {
        scene.meshes.erase(GetId());
    });
}

PXR_NAMESPACE_CLOSE_SCOPE
