// Colour management through OpenColorIO. The rendering space is scene-linear
// Rec.709. The config is $OCIO when set and loadable, else the project's own
// (shading/ocio/config.ocio, installed beside the binaries).
#pragma once

#include "core/image.h"
#include "core/math.h"

#include <memory>
#include <string>

namespace dermis {

class ColorManager {
  public:
    static ColorManager& instance();

    // Path of the config in use ("" if none could be loaded: then only the
    // built-in sRGB/linear/raw conversions work).
    const std::string& configPath() const;

    // Canonical name of a colour space, resolving aliases ("sRGB" ->
    // "srgb_texture"); "" when the config does not know it.
    std::string canonicalName(const std::string& colorSpace) const;
    bool isData(const std::string& colorSpace) const;
    bool isSceneLinear(const std::string& colorSpace) const;

    // Converts pixels in place from `colorSpace` to scene-linear. Channels past
    // the third (alpha) are left alone. Returns "" or a one-line error.
    std::string toSceneLinear(Image& image, const std::string& colorSpace) const;
    // Display-referred copy of a scene-linear image (display/view of the config;
    // empty strings pick its defaults), values in [0,1].
    std::string toDisplay(const Image& linear, Image& out, const std::string& display = "",
                          const std::string& view = "") const;

  private:
    ColorManager();
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Chromaticity of a black body at `kelvin` (1000..40000) as linear Rec.709,
// normalised to unit luminance (UsdLux colorTemperature).
RGB blackbodyColor(float kelvin);

// The sRGB transfer curves, for places that must not depend on a config.
float srgbToLinear(float v);
float linearToSrgb(float v);

} // namespace dermis
