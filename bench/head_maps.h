// A wavelength-dependent map set for the shared head scan (which ships none):
// pores and fine wrinkles over its UV space as the specular normal map, and
// the per-channel diffuse maps from the profile-convolution route.
#pragma once

#include "render/scene.h"

#include <string>

namespace dermis::bench {

// Writes the maps into `dir` and turns every material of `scene` into a skin
// material that uses them. Returns "" or an error.
std::string attachHeadMaps(SceneDesc& scene, const std::string& dir, int size = 1024,
                           float texelMm = 0.25f);

} // namespace dermis::bench
