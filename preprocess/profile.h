// Skin diffusion profiles and the synthetic convolution route (TECHNIQUE
// section 3): without photographs, each colour channel's normal map is the
// surface normal field blurred by that channel's normalised diffusion profile,
// then renormalised.
#pragma once

#include "normalmap.h"
#include "progress.h"

#include <array>
#include <string>
#include <vector>

namespace dermis {

// One term of a sum-of-Gaussians profile: weight_k * G(variance, r) with
// G(v, r) = exp(-r^2 / 2v) / (2 pi v), variance in mm^2.
struct GaussianTerm {
    float variance;
    RGB weight;
};

// d'Eon & Luebke 2007 (GPU Gems 3, ch. 14) six-Gaussian fit of skin's
// profile; each channel's weights sum to 1.
const std::vector<GaussianTerm>& skinProfile();

// Fits a sum of Gaussians (variances 0.0005 * 3^j mm^2, sigma 0.02 to 18 mm; non-negative
// weights by least squares, each channel's summing to 1) to a radial profile given as the
// energy that lands in each annulus: `edgesMm` holds n + 1 increasing radii, `energy[k]` the n
// energies of channel k. Empty when the input is unusable or a channel has no energy.
std::vector<GaussianTerm> fitGaussianProfile(const std::vector<double>& edgesMm,
                                             const std::array<std::vector<double>, 3>& energy);

// One normal map per colour channel, R, G, B.
struct ChannelNormals {
    std::array<Image, 3> normal;
    std::array<double, 3> meanChangeDeg{};        // mean angle to the input normal, per channel
    double angleRG = 0, angleGB = 0, angleRB = 0; // mean angles between channel maps
    double holeFraction = 0;                      // input texels that were holes (or empty)
};

// Convolves a texture-space normal map (any unit vectors; holes allowed) with
// each channel's profile, per chart when `charts` is given (empty texels pass
// through unchanged, holes get the blurred neighbourhood, or (0,0,1) without
// one). The profile's channel weights are normalised here. `texelMm` is the
// size of a texel in mm. Returns false with one line per problem in `errors`.
bool convolveWithProfile(const Image& normals, const ChartMap* charts, float texelMm,
                         const std::vector<GaussianTerm>& profile, ChannelNormals& out,
                         std::vector<std::string>& errors, const ProgressFn& progress = {});

} // namespace dermis
