// The photographs of one spherical-gradient capture (TECHNIQUE section 2) and
// their loader.
//
// Naming convention inside an input directory (any extension OIIO reads):
//   cross_c, cross_x, cross_y, cross_z            required: constant pattern and the
//                                                 gradients (w_i + 1) / 2, cross-polarised
//   parallel_c, parallel_x, parallel_y, parallel_z optional, all four or none
//   view                                           optional: per-pixel unit direction from
//                                                 the surface towards the camera (data: float,
//                                                 or 0.5 v + 0.5 in 8/16-bit files)
// e.g. cross_c.exr, cross_x.exr, ..., parallel_z.exr. All images must share one
// size and have at least 3 channels (RGB; extra channels are ignored).
// 8/16-bit images are linearised from sRGB, float images taken as scene-linear,
// unless a colour space is given: then every photograph is converted from it.
#pragma once

#include "core/image.h"

#include <array>
#include <string>
#include <vector>

namespace dermis {

enum Pattern { kPatternC = 0, kPatternX = 1, kPatternY = 2, kPatternZ = 3 };
constexpr int kPatternCount = 4;
// File stem suffixes in Pattern order.
constexpr const char* kPatternNames[kPatternCount] = {"c", "x", "y", "z"};

struct ImageSet {
    std::array<Image, kPatternCount> cross;
    std::array<Image, kPatternCount> parallel; // all empty when there is no parallel set
    Image view;                                // empty: use the constant view direction
    // Where each image came from, for error messages ("cross_x.exr" or a label).
    std::array<std::string, kPatternCount> crossNames, parallelNames;
    std::string viewName;
    // Some photograph came from an integer file (so 1.0 is the sensor's ceiling).
    bool integerSource = false;

    bool hasParallel() const { return !parallel[kPatternC].empty(); }
    int width() const { return cross[kPatternC].width; }
    int height() const { return cross[kPatternC].height; }
};

// Paths of one capture; empty strings are absent images.
struct ImageSetPaths {
    std::array<std::string, kPatternCount> cross, parallel;
    std::string view;
    std::vector<std::string> all() const; // the non-empty ones
};

// Finds the images of a capture in a directory by the naming convention.
// An unreadable directory or two files for one image go to `errors`, one line
// each; absent images are left empty (see missingImages).
ImageSetPaths findImageSet(const std::string& directory, std::vector<std::string>& errors);

// One line per required image (cross_c..cross_z) without a path; `where`
// names the directory searched ("" when the paths were given one by one).
std::vector<std::string> missingImages(const ImageSetPaths& paths, const std::string& where);

// Checks that a set is complete and consistent: required images present,
// parallel set all-or-nothing, one size, >= 3 channels, no all-dark image.
// One line per problem, naming the file. Empty when the set is usable.
std::vector<std::string> validateImageSet(const ImageSet& set);

// Loads and validates a capture. `colorSpace` "" picks per file as described
// above. Returns false with one line per problem in `errors`.
bool loadImageSet(const ImageSetPaths& paths, const std::string& colorSpace, ImageSet& out,
                  std::vector<std::string>& errors);

} // namespace dermis
