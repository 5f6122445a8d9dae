// Photometric stereo from polarised spherical gradient illumination
// (Ma et al. 2007; TECHNIQUE section 2): per-channel diffuse normals, the
// specular normal, diffuse and specular albedo.
//
// Normals come out in the images' frame (the frame the gradient patterns were
// defined in: world or camera space), not in tangent space: re-expressing them
// per texel needs the mesh's frame in those pixels, which is the bake stage's
// job (see toTangentSpace in normalmap.h).
#pragma once

#include "imageset.h"

#include <array>
#include <string>
#include <vector>

namespace dermis {

struct PhotometricParams {
    // Unit direction from the surface towards the camera, in the images' frame;
    // used where the set has no per-pixel view image (or it is unusable there).
    Vec3 view = Vec3(0, 0, 1);
    // A pixel is dark, hence masked, where its constant-pattern value is below
    // this fraction of the image's robust maximum (per channel for diffuse).
    float darkThreshold = 0.02f;
    // A pixel is clipped, hence masked, where an input reaches this value.
    // Diffuse channel k looks at channel k of the cross images; the specular
    // normal at every channel of every image. Infinity disables the test.
    float clipLevel = kInfinity;
    // The robust maximum is this percentile of the positive, finite values.
    float robustPercentile = 0.99f;
};

struct PhotometricResult {
    std::array<Image, 3> diffuseNormal; // per colour channel R, G, B; unit vectors
    Image specularNormal;               // unit; empty without a parallel set
    Image diffuseAlbedo;                // proportional to C_cross (RGB, >= 0)
    Image specularAlbedo;               // proportional to C_par - C_cross (RGB, >= 0)
    // 4 channels: 1 where the R, G, B, specular normal was measured, 0 where it
    // is a fallback (specular normal, else the mean of the measured channel
    // normals, else (0,0,1)).
    Image measured;
    std::array<double, 4> maskedFraction{}; // R, G, B, specular: masked pixels / all pixels
    // Mean angles (degrees) between maps, over pixels where both were measured.
    double angleRG = 0, angleGB = 0, angleRB = 0;
    std::array<double, 3> angleToSpecular{}; // R, G, B against the specular normal
};

// `errors` receives one line per unusable parameter or input problem.
bool computePhotometricNormals(const ImageSet& set, const PhotometricParams& params,
                               PhotometricResult& out, std::vector<std::string>& errors);

// The `percentile` (0..1) of the positive finite values of channel `channel`
// (or of all of the first 3 channels when channel < 0); 0 if there are none.
float robustMaximum(const Image& image, int channel, float percentile);

} // namespace dermis
