#include "photometric.h"

#include "normalmap.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace dermis {

float robustMaximum(const Image& image, int channel, float percentile) {
    const size_t pixels = size_t(image.width) * size_t(image.height);
    // A few million samples pin a percentile well enough; stride through bigger images.
    const size_t stride = std::max<size_t>(1, pixels / (size_t(1) << 22));
    std::vector<float> values;
    values.reserve(pixels / stride + 1);
    const int c0 = channel < 0 ? 0 : channel,
              c1 = channel < 0 ? std::min(3, image.channels) : channel + 1;
    for (size_t i = 0; i < pixels; i += stride)
        for (int c = c0; c < c1; ++c) {
            const float v = image.pixels[i * image.channels + c];
            if (std::isfinite(v) && v > 0.0f) values.push_back(v);
        }
    if (values.empty()) return 0.0f;
    const size_t k = std::min(
        values.size() - 1, size_t(std::clamp(percentile, 0.0f, 1.0f) * float(values.size() - 1)));
    std::nth_element(values.begin(), values.begin() + k, values.end());
    return values[k];
}

namespace {

// Direction from the four pattern values: (2 P_x - P_c, 2 P_y - P_c, 2 P_z - P_c).
// Valid only when the constant value is bright enough and the gradient says something.
bool gradientDirection(float c, float x, float y, float z, float darkLevel, Vec3& dir) {
    if (!(c > darkLevel) || !(c > 0.0f)) return false;
    const Vec3 g(2.0f * x - c, 2.0f * y - c, 2.0f * z - c);
    if (!isFinite(g) || !(glm::length(g) > 1e-3f * c)) return false;
    dir = glm::normalize(g);
    return true;
}

} // namespace

bool computePhotometricNormals(const ImageSet& set, const PhotometricParams& params,
                               PhotometricResult& out, std::vector<std::string>& errors) {
    const size_t errorsBefore = errors.size();
    const std::vector<std::string> problems = validateImageSet(set);
    errors.insert(errors.end(), problems.begin(), problems.end());
    if (!(params.darkThreshold >= 0.0f && params.darkThreshold < 1.0f))
        errors.push_back("dark threshold " + std::to_string(params.darkThreshold) +
                         " must be in [0, 1)");
    if (!(params.clipLevel > 0.0f))
        errors.push_back("clip level " + std::to_string(params.clipLevel) + " must be positive");
    if (!(glm::length(params.view) > 0.5f) || !isFinite(params.view))
        errors.push_back("view direction must be a finite non-zero vector");
    if (!(params.robustPercentile > 0.0f && params.robustPercentile <= 1.0f))
        errors.push_back("robust percentile must be in (0, 1]");
    if (errors.size() > errorsBefore) return false;

    const int w = set.width(), h = set.height();
    const bool spec = set.hasParallel();
    const Vec3 defaultView = glm::normalize(params.view);
    const float clip = params.clipLevel;

    Vec3 darkLevel;
    for (int k = 0; k < 3; ++k)
        darkLevel[k] =
            params.darkThreshold * robustMaximum(set.cross[kPatternC], k, params.robustPercentile);
    // The specular signal per pattern is the mean over channels of parallel - cross.
    std::array<Image, kPatternCount> specular;
    float specDark = 0.0f;
    if (spec) {
        for (int p = 0; p < kPatternCount; ++p) {
            specular[p] = Image(w, h, 1);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    specular[p].at(x, y)[0] = glm::dot(
                        set.parallel[p].rgb(x, y) - set.cross[p].rgb(x, y), Vec3(1.0f / 3.0f));
        }
        specDark =
            params.darkThreshold * robustMaximum(specular[kPatternC], 0, params.robustPercentile);
    }

    PhotometricResult res;
    for (Image& n : res.diffuseNormal)
        n = Image(w, h, 3);
    res.diffuseAlbedo = Image(w, h, 3);
    res.measured = Image(w, h, 4);
    if (spec) {
        res.specularNormal = Image(w, h, 3);
        res.specularAlbedo = Image(w, h, 3);
    }

    tbb::parallel_for(tbb::blocked_range<int>(0, h), [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y)
            for (int x = 0; x < w; ++x) {
                std::array<Vec3, kPatternCount> cross, par;
                bool finite = true;
                for (int p = 0; p < kPatternCount; ++p) {
                    cross[p] = set.cross[p].rgb(x, y);
                    par[p] = spec ? set.parallel[p].rgb(x, y) : Vec3(0);
                    finite = finite && isFinite(cross[p]) && isFinite(par[p]);
                }
                Vec3 diffuse[3];
                bool valid[3];
                for (int k = 0; k < 3; ++k) {
                    bool clipped = false;
                    for (int p = 0; p < kPatternCount; ++p)
                        clipped = clipped || cross[p][k] >= clip;
                    valid[k] = finite && !clipped &&
                               gradientDirection(cross[kPatternC][k], cross[kPatternX][k],
                                                 cross[kPatternY][k], cross[kPatternZ][k],
                                                 darkLevel[k], diffuse[k]);
                }
                Vec3 specN(0);
                bool specValid = false;
                if (spec && finite) {
                    bool clipped = false;
                    for (int p = 0; p < kPatternCount; ++p)
                        clipped = clipped || maxComponent(cross[p]) >= clip ||
                                  maxComponent(par[p]) >= clip;
                    Vec3 r;
                    if (!clipped &&
                        gradientDirection(specular[kPatternC].at(x, y)[0],
                                          specular[kPatternX].at(x, y)[0],
                                          specular[kPatternY].at(x, y)[0],
                                          specular[kPatternZ].at(x, y)[0], specDark, r)) {
                        Vec3 v = defaultView;
                        if (!set.view.empty()) v = safeNormalize(set.view.rgb(x, y), defaultView);
                        // r = -v (light from behind the camera's own direction) has no half vector.
                        const Vec3 half = r + v;
                        if (glm::length(half) > 1e-3f) {
                            specN = glm::normalize(half);
                            specValid = true;
                        }
                    }
                }
                Vec3 meanDiffuse(0);
                for (int k = 0; k < 3; ++k)
                    if (valid[k]) meanDiffuse += diffuse[k];
                meanDiffuse = safeNormalize(meanDiffuse, defaultNormal());
                const Vec3 diffuseFallback = specValid ? specN : meanDiffuse;
                float* m = res.measured.at(x, y);
                for (int k = 0; k < 3; ++k) {
                    res.diffuseNormal[k].setRgb(x, y, valid[k] ? diffuse[k] : diffuseFallback);
                    m[k] = valid[k] ? 1.0f : 0.0f;
                }
                m[3] = specValid ? 1.0f : 0.0f;
                for (int k = 0; k < 3; ++k) {
                    const float a = cross[kPatternC][k];
                    res.diffuseAlbedo.at(x, y)[k] = std::isfinite(a) ? std::max(0.0f, a) : 0.0f;
                }
                if (spec) {
                    res.specularNormal.setRgb(x, y, specValid ? specN : meanDiffuse);
                    for (int k = 0; k < 3; ++k) {
                        const float s = par[kPatternC][k] - cross[kPatternC][k];
                        res.specularAlbedo.at(x, y)[k] =
                            std::isfinite(s) ? std::max(0.0f, s) : 0.0f;
                    }
                }
            }
    });

    const double pixels = double(w) * double(h);
    for (int c = 0; c < 4; ++c) {
        size_t masked = 0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                masked += res.measured.at(x, y)[c] == 0.0f;
        res.maskedFraction[c] = (c == 3 && !spec) ? 1.0 : double(masked) / pixels;
    }
    // Angles only between measured pixels: fallbacks would bias them towards 0.
    auto bothMeasured = [&](int a, int b) {
        std::vector<uint8_t> mask(size_t(w) * h);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const float* m = res.measured.at(x, y);
                mask[size_t(y) * w + x] = m[a] > 0.0f && m[b] > 0.0f;
            }
        return mask;
    };
    std::vector<uint8_t> mask = bothMeasured(0, 1);
    res.angleRG = meanAngleDeg(res.diffuseNormal[0], res.diffuseNormal[1], &mask);
    mask = bothMeasured(1, 2);
    res.angleGB = meanAngleDeg(res.diffuseNormal[1], res.diffuseNormal[2], &mask);
    mask = bothMeasured(0, 2);
    res.angleRB = meanAngleDeg(res.diffuseNormal[0], res.diffuseNormal[2], &mask);
    if (spec)
        for (int k = 0; k < 3; ++k) {
            mask = bothMeasured(k, 3);
            res.angleToSpecular[k] = meanAngleDeg(res.diffuseNormal[k], res.specularNormal, &mask);
        }
    out = std::move(res);
    return true;
}

} // namespace dermis
