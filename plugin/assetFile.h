// Texture assets that are not plain files (members of USDZ packages, URIs that only a
// pipeline's ArResolver understands) as files that OpenImageIO opens by name: the asset's
// bytes, read through Ar, written once into the texture cache folder. The engine, its header
// checks and its limits then read it like any other file.
#pragma once

#include "pxr/pxr.h"

#include <string>

PXR_NAMESPACE_OPEN_SCOPE

namespace HdDermis {

// A file for an asset USD resolved to `resolved` (authored as `authored`, for the resolver's
// timestamp): `resolved` itself when it is a plain file (no Ar call), else the local copy,
// named by the asset's version (its timestamp and size, or its bytes' hash where the resolver
// gives no timestamp), so that a new version is a new file. "" and `error` when it cannot be
// read (then the material's fallback applies).
std::string LocalAssetFile(const std::string& authored, const std::string& resolved,
                           std::string* error);

} // namespace HdDermis

PXR_NAMESPACE_CLOSE_SCOPE
