#include "profile.h"

#include "filter.h"

#include <cmath>

namespace dermis {

const std::vector<GaussianTerm>& skinProfile() {
    static const std::vector<GaussianTerm> profile = {
        {0.0064f, RGB(0.233f, 0.455f, 0.649f)}, {0.0484f, RGB(0.100f, 0.336f, 0.344f)},
        {0.187f, RGB(0.118f, 0.198f, 0.0f)},    {0.567f, RGB(0.113f, 0.007f, 0.007f)},
        {1.99f, RGB(0.358f, 0.004f, 0.0f)},     {7.41f, RGB(0.078f, 0.0f, 0.0f)}};
    return profile;
}

bool convolveWithProfile(const Image& normals, const ChartMap* charts, float texelMm,
                         const std::vector<GaussianTerm>& profile, ChannelNormals& out,
                         std::vector<std::string>& errors, const ProgressFn& progress) {
    const size_t errorsBefore = errors.size();
    if (charts && charts->empty()) charts = nullptr;
    if (normals.empty() || normals.channels < 3)
        errors.push_back("normal map: " + std::to_string(normals.channels) +
                         " channel(s), need at least 3 (x, y, z)");
    if (!(texelMm > 0.0f) || !std::isfinite(texelMm))
        errors.push_back("texel size " + std::to_string(texelMm) + " mm must be positive");
    if (charts && (charts->width != normals.width || charts->height != normals.height))
        errors.push_back("chart map size " + std::to_string(charts->width) + "x" +
                         std::to_string(charts->height) + " differs from the normal map's (" +
                         std::to_string(normals.width) + "x" + std::to_string(normals.height) +
                         ")");
    RGB total(0);
    for (const GaussianTerm& t : profile) {
        if (!(t.variance > 0.0f) || !std::isfinite(t.variance) || !isFinite(t.weight) ||
            t.weight.x < 0 || t.weight.y < 0 || t.weight.z < 0) {
            errors.push_back("profile: each term needs a positive variance and weights >= 0");
            break;
        }
        total += t.weight;
    }
    if (!(total.x > 0.0f && total.y > 0.0f && total.z > 0.0f))
        errors.push_back("profile: every channel needs a positive total weight");
    if (errors.size() > errorsBefore) return false;

    const int w = normals.width, h = normals.height;
    const Image unit = sanitizeNormals(normals);
    std::array<Image, 3> acc = {Image(w, h, 3), Image(w, h, 3), Image(w, h, 3)};
    for (size_t i = 0; i < profile.size(); ++i) {
        const RGB weight = profile[i].weight / total;
        reportProgress(progress, "profile convolution", double(i) / double(profile.size()));
        if (maxComponent(weight) <= 0.0f) continue;
        // Every channel blurs with the same Gaussian: filter once, weight thrice.
        const Image blurred = blurPerChart(unit, charts, std::sqrt(profile[i].variance) / texelMm);
        for (int k = 0; k < 3; ++k)
            if (weight[k] > 0.0f)
                for (size_t p = 0; p < blurred.pixels.size(); ++p)
                    acc[k].pixels[p] += weight[k] * blurred.pixels[p];
    }
    reportProgress(progress, "profile convolution", 1.0);

    ChannelNormals res;
    size_t holes = 0;
    for (int k = 0; k < 3; ++k) {
        res.normal[k] = Image(w, h, 3);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const bool empty = charts && charts->at(x, y) < 0;
                if (k == 0) holes += empty || !isValidNormal(unit.rgb(x, y));
                res.normal[k].setRgb(x, y,
                                     empty ? passThroughNormal(normals.rgb(x, y))
                                           : safeNormalize(acc[k].rgb(x, y), defaultNormal()));
            }
    }
    const std::vector<uint8_t> inChart = chartMask(charts, w, h);
    for (int k = 0; k < 3; ++k)
        res.meanChangeDeg[k] = meanAngleDeg(res.normal[k], unit, &inChart);
    res.angleRG = meanAngleDeg(res.normal[0], res.normal[1], &inChart);
    res.angleGB = meanAngleDeg(res.normal[1], res.normal[2], &inChart);
    res.angleRB = meanAngleDeg(res.normal[0], res.normal[2], &inChart);
    res.holeFraction = double(holes) / (double(w) * double(h));
    out = std::move(res);
    return true;
}

} // namespace dermis
