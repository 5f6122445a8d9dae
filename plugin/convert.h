// VtValue / Gf -> the plain structs of translate.h. The only place where pxr
// value types are unpacked, so that every Sync reads values the same way.
#pragma once

#include "translate.h"

#include "pxr/base/gf/matrix4d.h"
#include "pxr/base/vt/value.h"
#include "pxr/imaging/hd/enums.h"
#include "pxr/pxr.h"

#include <string>
#include <vector>

PXR_NAMESPACE_OPEN_SCOPE

namespace HdDermis {

// Scalars, vectors (float, double, half), tokens, strings and asset paths;
// anything else becomes UnsupportedValue naming its type.
dermis::hydra::ParamValue ToParamValue(const VtValue& v);

// Arrays of float, double, half (1 to 4 components) and int; a scalar is a
// one-element array. Other types give components == 0 and their type name.
dermis::hydra::PrimvarInput ToPrimvar(const VtValue& v, HdInterpolation interpolation);

dermis::hydra::Matrix4d ToMatrix(const GfMatrix4d& m);

// Sends translation messages to TF_WARN.
void Warn(const std::vector<std::string>& messages);

} // namespace HdDermis

PXR_NAMESPACE_CLOSE_SCOPE
