// Writing AOVs: linear EXR as rendered, or display-referred PNG/JPEG through
// OpenColorIO (colour and albedo), with data AOVs remapped for viewing.
#pragma once

#include "film.h"

#include <string>

namespace dermis {

// Returns "" or a one-line error. The format follows the extension.
std::string writeAov(const Film& film, Aov aov, const std::string& path);
// Display-referred RGB of a linear image (sRGB display, config default view).
Image toDisplayImage(const Image& linear);
bool isDisplayFormat(const std::string& path);

} // namespace dermis
