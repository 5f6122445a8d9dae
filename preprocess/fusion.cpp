#include "fusion.h"

#include "filter.h"

#include <cmath>

namespace dermis {

Vec3 rotateLike(const Vec3& from, const Vec3& to, const Vec3& v) {
    const Vec3 c = glm::cross(from, to);
    const float sinT = glm::length(c);
    if (!(sinT > 1e-6f)) return v;
    const float cosT = glm::dot(from, to);
    const Vec3 u = c / sinT;
    const Vec3 r = v * cosT + glm::cross(u, v) * sinT + u * (glm::dot(u, v) * (1.0f - cosT));
    return safeNormalize(r, v);
}

bool fuseLowFrequency(const Image& measured, const Image& mesh, const ChartMap* charts,
                      const FusionParams& params, FusionResult& out,
                      std::vector<std::string>& errors, const ProgressFn& progress) {
    const size_t errorsBefore = errors.size();
    if (charts && charts->empty()) charts = nullptr;
    auto size = [](int w, int h) { return std::to_string(w) + "x" + std::to_string(h); };
    if (measured.empty() || measured.channels < 3)
        errors.push_back("measured normal map: " + std::to_string(measured.channels) +
                         " channel(s), need at least 3 (x, y, z)");
    if (mesh.empty() || mesh.channels < 3)
        errors.push_back("mesh normal map: " + std::to_string(mesh.channels) +
                         " channel(s), need at least 3 (x, y, z)");
    if (mesh.width != measured.width || mesh.height != measured.height)
        errors.push_back("mesh normal map size " + size(mesh.width, mesh.height) +
                         " differs from the measured map's (" +
                         size(measured.width, measured.height) + ")");
    if (charts && (charts->width != measured.width || charts->height != measured.height))
        errors.push_back("chart map size " + size(charts->width, charts->height) +
                         " differs from the measured map's (" +
                         size(measured.width, measured.height) + ")");
    if (!(params.sigma > 0.0f) || !std::isfinite(params.sigma))
        errors.push_back("sigma " + std::to_string(params.sigma) + " texels must be positive");
    if (errors.size() > errorsBefore) return false;

    const int w = measured.width, h = measured.height;
    const Image m = sanitizeNormals(measured), t = sanitizeNormals(mesh);
    reportProgress(progress, "low-frequency fusion", 0.0);
    const Image sm = blurPerChart(m, charts, params.sigma);
    reportProgress(progress, "low-frequency fusion", 0.5);
    const Image st = blurPerChart(t, charts, params.sigma);
    reportProgress(progress, "low-frequency fusion", 1.0);

    FusionResult res;
    res.normal = Image(w, h, 3);
    size_t empty = 0, fallbacks = 0, corrected = 0;
    double sumAngle = 0.0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (charts && charts->at(x, y) < 0) {
                res.normal.setRgb(x, y, passThroughNormal(measured.rgb(x, y)));
                ++empty;
                continue;
            }
            const Vec3 mi = m.rgb(x, y), ti = t.rgb(x, y);
            const Vec3 smi = safeNormalize(sm.rgb(x, y), Vec3(0));
            const Vec3 sti = safeNormalize(st.rgb(x, y), Vec3(0));
            Vec3 result;
            if (!isValidNormal(mi)) {
                result = isValidNormal(ti) ? ti : isValidNormal(sti) ? sti : defaultNormal();
                ++fallbacks;
            } else if (!isValidNormal(sti)) {
                result = mi; // no mesh support nearby: nothing to correct with
                ++fallbacks;
            } else {
                // An antiparallel s_m, m pair has no defined rotation axis: s_t is used.
                if (glm::dot(smi, mi) < 0.0f && glm::length(glm::cross(smi, mi)) <= 1e-6f)
                    ++fallbacks;
                result = rotateLike(smi, mi, sti);
            }
            res.normal.setRgb(x, y, result);
            if (isValidNormal(mi)) {
                const double a = angleDeg(mi, result);
                sumAngle += a;
                res.maxCorrectionDeg = std::max(res.maxCorrectionDeg, a);
                ++corrected;
            }
        }
    const double pixels = double(w) * double(h);
    res.meanCorrectionDeg = corrected ? sumAngle / double(corrected) : 0.0;
    res.emptyFraction = double(empty) / pixels;
    res.fallbackFraction =
        pixels > double(empty) ? double(fallbacks) / (pixels - double(empty)) : 0.0;
    out = std::move(res);
    return true;
}

} // namespace dermis
