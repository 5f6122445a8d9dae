// glTF 2.0 (.gltf, .glb) into a SceneDesc: meshes with node transforms,
// cameras, KHR_lights_punctual, metallic-roughness materials (as
// UsdPreviewSurface equivalents), KHR_texture_transform,
// KHR_materials_emissive_strength, and the project's own extension
// DERMIS_materials_skin (see docs/gltf-extension.md), which turns a material
// into a skin material with wavelength-dependent normal maps.
#pragma once

#include "scene.h"

#include <string>

namespace dermis {

struct GltfLoadOptions {
    // glTF has no subdivision: a level here subdivides every mesh (Loop for
    // triangles). Per-mesh extras {"dermis": {"refineLevel": n, "scheme": "loop"}} also work.
    int refineLevel = 0;
    SubdivScheme scheme = SubdivScheme::Loop;
};

// Returns "" on success, else a one-line error naming the file. Problems that
// leave something renderable (a bad texture, an unsupported primitive) are
// warnings and loading goes on.
std::string loadGltf(const std::string& path, const GltfLoadOptions& options, SceneDesc* scene);
// The same from memory (for fuzzing): `baseDir` resolves external URIs.
std::string loadGltfFromMemory(const unsigned char* data, size_t size, const std::string& baseDir,
                               const GltfLoadOptions& options, SceneDesc* scene);

} // namespace dermis
