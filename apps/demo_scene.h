// The built-in demo: a procedural patch of skin (cheek-like curvature, pores
// and wrinkles in a height field) with its full map set made by the project
// itself: albedo, specular normal map (the true surface) and the three
// per-channel diffuse normal maps from the profile-convolution route of
// dermis-preprocess, written as a glTF asset with DERMIS_materials_skin, plus
// a procedural sky (lat-long EXR) and a low sun. The same asset is written as
// skin_patch.usda (UsdPreviewSurface with the DermisSkinAPI inputs) for Hydra.
#pragma once

#include <string>

namespace dermis {

struct DemoScene {
    std::string gltfPath;
    std::string usdaPath;
    std::string skyPath;
};

struct DemoOptions {
    int textureSize = 512;
    float patchMm = 20.0f; // side of the patch; the scene is in centimetres
    unsigned seed = 7;
};

// Writes the asset into `directory` (created if needed). Returns "" or an error.
std::string generateDemoScene(const std::string& directory, DemoScene* out,
                              const DemoOptions& options = DemoOptions());

} // namespace dermis
