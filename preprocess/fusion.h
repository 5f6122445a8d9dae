// Low-frequency replacement (Nehab et al. 2005; TECHNIQUE section 4): keep a
// measured normal map's high frequencies, take its low frequencies from the
// mesh. Per texel, the mesh normal smoothed (s_t) is rotated by the rotation
// taking the smoothed measured normal (s_m) to the measured normal (m).
// Both maps must be in the same space (tangent or object) and texel grid.
#pragma once

#include "normalmap.h"
#include "progress.h"

#include <string>
#include <vector>

namespace dermis {

struct FusionParams {
    float sigma = 8.0f; // Gaussian sigma in texels, the same on both fields
};

struct FusionResult {
    Image normal;                 // unit vectors; empty texels as they came in
    double meanCorrectionDeg = 0; // mean angle between measured and fused, chart texels
    double maxCorrectionDeg = 0;
    double fallbackFraction = 0; // chart texels with no usable m, s_t or rotation
    double emptyFraction = 0;    // texels outside every chart
};

// Charts (optional) keep each blur inside its chart: no bleeding across UV
// seams; empty texels (chart -1) pass through unchanged (made finite). Where
// m is a hole the mesh normal is used (else s_t, else (0,0,1)); where the
// mesh has no support the measurement is kept. One line per problem in `errors`.
bool fuseLowFrequency(const Image& measured, const Image& mesh, const ChartMap* charts,
                      const FusionParams& params, FusionResult& out,
                      std::vector<std::string>& errors, const ProgressFn& progress = {});

// The rotation taking unit `from` to unit `to`, applied to `v` (Rodrigues).
// When |from x to| is below 1e-6 the rotation is not defined well: returns v.
Vec3 rotateLike(const Vec3& from, const Vec3& to, const Vec3& v);

} // namespace dermis
