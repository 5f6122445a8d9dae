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

std::vector<GaussianTerm> fitGaussianProfile(const std::vector<double>& edgesMm,
                                             const std::array<std::vector<double>, 3>& energy) {
    constexpr int kTerms = 14;
    const size_t n = edgesMm.size() < 2 ? 0 : edgesMm.size() - 1;
    if (n == 0) return {};
    for (size_t i = 0; i < n; ++i)
        if (!(edgesMm[i + 1] > edgesMm[i]) || !(edgesMm[i] >= 0)) return {};
    std::vector<GaussianTerm> terms(kTerms);
    for (int j = 0; j < kTerms; ++j)
        terms[j] = {0.0005f * std::pow(3.0f, float(j)), RGB(0)};
    // The energy term j puts in annulus i: exp(-a^2 / 2v) - exp(-b^2 / 2v).
    std::vector<std::array<double, kTerms>> g(n);
    for (size_t i = 0; i < n; ++i)
        for (int j = 0; j < kTerms; ++j) {
            const double v = terms[j].variance, a = edgesMm[i], b = edgesMm[i + 1];
            g[i][j] = std::exp(-a * a / (2 * v)) - std::exp(-b * b / (2 * v));
        }
    for (int k = 0; k < 3; ++k) {
        if (energy[k].size() != n) return {};
        double m[kTerms][kTerms] = {}, v[kTerms] = {}, total = 0;
        for (size_t i = 0; i < n; ++i) {
            total += energy[k][i];
            for (int a = 0; a < kTerms; ++a) {
                v[a] += g[i][a] * energy[k][i];
                for (int b = 0; b < kTerms; ++b)
                    m[a][b] += g[i][a] * g[i][b];
            }
        }
        if (!(total > 0) || !std::isfinite(total)) return {};
        // Non-negative weights by projected coordinate descent (small and convex; the
        // Gaussians overlap, so plain least squares would go negative).
        double c[kTerms] = {};
        for (int it = 0; it < 5000; ++it)
            for (int a = 0; a < kTerms; ++a) {
                double rest = v[a];
                for (int b = 0; b < kTerms; ++b)
                    if (b != a) rest -= m[a][b] * c[b];
                c[a] = m[a][a] > 0 ? std::max(0.0, rest / m[a][a]) : 0.0;
            }
        double sum = 0;
        for (double w : c)
            sum += w;
        if (!(sum > 0)) return {};
        for (int a = 0; a < kTerms; ++a)
            terms[a].weight[k] = float(c[a] / sum);
    }
    return terms;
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
