#include "convert.h"

#include "assetFile.h"

#include "pxr/base/gf/half.h"
#include "pxr/base/gf/vec2d.h"
#include "pxr/base/gf/vec2f.h"
#include "pxr/base/gf/vec2h.h"
#include "pxr/base/gf/vec3d.h"
#include "pxr/base/gf/vec3f.h"
#include "pxr/base/gf/vec3h.h"
#include "pxr/base/gf/vec4d.h"
#include "pxr/base/gf/vec4f.h"
#include "pxr/base/gf/vec4h.h"
#include "pxr/base/tf/diagnostic.h"
#include "pxr/base/tf/token.h"
#include "pxr/base/vt/array.h"
#include "pxr/base/vt/types.h"
#include "pxr/usd/sdf/assetPath.h"

PXR_NAMESPACE_OPEN_SCOPE

namespace HdDermis {

using dermis::Vec2;
using dermis::Vec3;
using dermis::Vec4;
namespace dh = dermis::hydra;

namespace {

template <class V> constexpr int kDim = int(V::dimension);
template <> constexpr int kDim<float> = 1;
template <> constexpr int kDim<double> = 1;
template <> constexpr int kDim<GfHalf> = 1;
template <> constexpr int kDim<int> = 1;

template <class V> float component(const V& v, int c) {
    return float(v[size_t(c)]);
}
template <> float component<float>(const float& v, int) {
    return v;
}
template <> float component<double>(const double& v, int) {
    return float(v);
}
template <> float component<GfHalf>(const GfHalf& v, int) {
    return float(v);
}
template <> float component<int>(const int& v, int) {
    return float(v);
}

// Fills `out` when `v` holds a VtArray<T> or a single T.
template <class T> bool fromArray(const VtValue& v, dh::PrimvarInput* out) {
    auto append = [&](const T& e) {
        for (int c = 0; c < kDim<T>; ++c)
            out->values.push_back(component(e, c));
    };
    if (v.IsHolding<VtArray<T>>()) {
        const VtArray<T>& a = v.UncheckedGet<VtArray<T>>();
        out->values.reserve(a.size() * size_t(kDim<T>));
        for (const T& e : a)
            append(e);
    } else if (v.IsHolding<T>()) {
        append(v.UncheckedGet<T>());
    } else {
        return false;
    }
    out->components = kDim<T>;
    return true;
}

} // namespace

dh::ParamValue ToParamValue(const VtValue& v) {
    if (v.IsEmpty()) return std::monostate();
    if (v.IsHolding<bool>()) return v.UncheckedGet<bool>();
    if (v.IsHolding<int>()) return v.UncheckedGet<int>();
    if (v.IsHolding<float>()) return v.UncheckedGet<float>();
    if (v.IsHolding<double>()) return float(v.UncheckedGet<double>());
    if (v.IsHolding<GfHalf>()) return float(v.UncheckedGet<GfHalf>());
    if (v.IsHolding<GfVec2f>()) {
        const GfVec2f& g = v.UncheckedGet<GfVec2f>();
        return Vec2(g[0], g[1]);
    }
    if (v.IsHolding<GfVec2d>()) {
        const GfVec2d& g = v.UncheckedGet<GfVec2d>();
        return Vec2(float(g[0]), float(g[1]));
    }
    if (v.IsHolding<GfVec3f>()) {
        const GfVec3f& g = v.UncheckedGet<GfVec3f>();
        return Vec3(g[0], g[1], g[2]);
    }
    if (v.IsHolding<GfVec3d>()) {
        const GfVec3d& g = v.UncheckedGet<GfVec3d>();
        return Vec3(float(g[0]), float(g[1]), float(g[2]));
    }
    if (v.IsHolding<GfVec4f>()) {
        const GfVec4f& g = v.UncheckedGet<GfVec4f>();
        return Vec4(g[0], g[1], g[2], g[3]);
    }
    if (v.IsHolding<GfVec4d>()) {
        const GfVec4d& g = v.UncheckedGet<GfVec4d>();
        return Vec4(float(g[0]), float(g[1]), float(g[2]), float(g[3]));
    }
    if (v.IsHolding<TfToken>()) return v.UncheckedGet<TfToken>().GetString();
    if (v.IsHolding<std::string>()) return v.UncheckedGet<std::string>();
    if (v.IsHolding<SdfAssetPath>()) {
        // Packaged and resolver-only assets become local files: the engine reads files.
        const SdfAssetPath& a = v.UncheckedGet<SdfAssetPath>();
        std::string error;
        const std::string file = LocalAssetFile(a.GetAssetPath(), a.GetResolvedPath(), &error);
        if (!error.empty())
            TF_WARN("Dermis: asset '%s' (resolved '%s'): %s", a.GetAssetPath().c_str(),
                    a.GetResolvedPath().c_str(), error.c_str());
        return dh::AssetPath{a.GetAssetPath(), file};
    }
    return dh::UnsupportedValue{v.GetTypeName()};
}

dh::PrimvarInput ToPrimvar(const VtValue& v, HdInterpolation interpolation) {
    dh::PrimvarInput p;
    switch (interpolation) {
    case HdInterpolationConstant:
        p.interpolation = dh::Interpolation::Constant;
        break;
    case HdInterpolationUniform:
        p.interpolation = dh::Interpolation::Uniform;
        break;
    case HdInterpolationVarying:
        p.interpolation = dh::Interpolation::Varying;
        break;
    case HdInterpolationVertex:
        p.interpolation = dh::Interpolation::Vertex;
        break;
    case HdInterpolationFaceVarying:
        p.interpolation = dh::Interpolation::FaceVarying;
        break;
    default:
        p.interpolation = dh::Interpolation::Instance;
        break;
    }
    p.typeName = v.GetTypeName();
    const bool ok = fromArray<float>(v, &p) || fromArray<GfVec2f>(v, &p) ||
                    fromArray<GfVec3f>(v, &p) || fromArray<GfVec4f>(v, &p) ||
                    fromArray<double>(v, &p) || fromArray<GfVec2d>(v, &p) ||
                    fromArray<GfVec3d>(v, &p) || fromArray<GfVec4d>(v, &p) ||
                    fromArray<GfHalf>(v, &p) || fromArray<GfVec2h>(v, &p) ||
                    fromArray<GfVec3h>(v, &p) || fromArray<GfVec4h>(v, &p) || fromArray<int>(v, &p);
    if (!ok) {
        p.components = 0;
        p.values.clear();
    }
    return p;
}

dh::Matrix4d ToMatrix(const GfMatrix4d& m) {
    dh::Matrix4d out;
    const double* d = m.GetArray();
    for (size_t i = 0; i < 16; ++i)
        out[i] = d[i];
    return out;
}

void Warn(const std::vector<std::string>& messages) {
    for (const std::string& m : messages)
        TF_WARN("Dermis: %s", m.c_str());
}

} // namespace HdDermis

PXR_NAMESPACE_CLOSE_SCOPE
