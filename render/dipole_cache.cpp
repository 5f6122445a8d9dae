#include "dipole_cache.h"

#include "core/log.h"
#include "core/rng.h"
#include "grid_cells.h"
#include "medium.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <unordered_set>

namespace dermis {

DipoleMedium dipoleMediumFromMaterial(const MaterialDesc& mat, const RGB& albedo) {
    const Medium m = mediumFromMaterial(mat.scattering, albedo);
    DipoleMedium d;
    d.eta = m.eta;
    d.sigmaSPrime = m.sigmaS;
    d.sigmaA = glm::max(m.sigmaT - m.sigmaS, RGB(0));
    return d;
}

namespace {

constexpr uint32_t kTrianglesPerTask = 512;

// Irradiance samples on one instance: per triangle, floor(area / s^2) samples plus one more
// with the fractional remainder's probability, each standing for s^2 of surface (unbiased
// in expectation, and no triangle is too small to be sampled). Per-triangle random
// streams and ordered concatenation keep the result independent of the thread count.
// Cells of a grid (of the focus radius) within one cell of a focus point: a point in one of
// them is within about two radii of what the camera sees.
struct FocusGrid {
    GridCells grid;
    std::unordered_set<uint64_t> cells;
    FocusGrid(const std::vector<Vec3>& points, float radius) : grid{radius} {
        for (const Vec3& p : points) {
            const glm::ivec3 c = grid.cellOf(p);
            for (int z = -1; z <= 1; ++z)
                for (int y = -1; y <= 1; ++y)
                    for (int x = -1; x <= 1; ++x)
                        cells.insert(GridCells::key(c + glm::ivec3(x, y, z)));
        }
    }
    bool near(const Vec3& p) const {
        return cells.empty() || cells.count(GridCells::key(grid.cellOf(p))) > 0;
    }
};

std::vector<IrradianceSample> sampleInstance(const World& world, int instance, float spacing,
                                             float farSpacing, const FocusGrid& focus,
                                             const std::function<bool(int material)>& sampled,
                                             const IrradianceFn& irradiance, uint64_t seed,
                                             PathCounters& counters, size_t* focusSamples) {
    const size_t triangles = world.triangleCount(instance);
    const size_t tasks = (triangles + kTrianglesPerTask - 1) / kTrianglesPerTask;
    std::vector<std::vector<IrradianceSample>> parts(tasks);
    std::vector<PathCounters> taskCounters(tasks);
    std::vector<size_t> taskFocus(tasks, 0);
    tbb::parallel_for(size_t(0), tasks, [&](size_t task) {
        const uint32_t t0 = uint32_t(task * kTrianglesPerTask);
        const uint32_t t1 = uint32_t(std::min<size_t>(triangles, t0 + kTrianglesPerTask));
        for (uint32_t tri = t0; tri < t1; ++tri) {
            if (!sampled(world.triangleMaterial(instance, tri))) continue;
            // Two streams: where the samples are, and their irradiance (so that the number of
            // rays does not move the samples).
            const uint64_t triangleSeed = hashCombine(seed, (uint64_t(instance) << 32) | tri);
            Rng rng(triangleSeed, 0x5eed), irradianceRng(triangleSeed, 0x1ab);
            SurfaceHit centre;
            world.surfacePoint(instance, tri, 1.0f / 3, 1.0f / 3, &centre);
            const bool dense = focus.near(centre.p);
            const float s = dense ? spacing : farSpacing, cell = s * s;
            const float expected = world.triangleArea(instance, tri) / cell;
            if (!std::isfinite(expected) || expected <= 0) continue;
            const int count = int(expected) + (rng.next() < expected - std::floor(expected));
            // Stratified over the triangle: the R2 sequence (Roberts 2018), rotated at random
            // per triangle, through Heitz's low-distortion map of the square onto the triangle
            // (2019). Uniform random points leave gaps and clumps of a few spacings, which a
            // mean over the samples near a shadow edge does not average away.
            const Vec2 offset(rng.next(), rng.next());
            for (int k = 0; k < count; ++k) {
                constexpr double kA1 = 0.7548776662466927, kA2 = 0.5698402909980532;
                Vec2 u(float(std::fmod(offset.x + k * kA1, 1.0)),
                       float(std::fmod(offset.y + k * kA2, 1.0)));
                if (u.y > u.x) {
                    u.x *= 0.5f;
                    u.y -= u.x;
                } else {
                    u.y *= 0.5f;
                    u.x -= u.y;
                }
                SurfaceHit at;
                world.surfacePoint(instance, tri, u.x, u.y, &at);
                const LayerIrradiance e = irradiance(at, irradianceRng, taskCounters[task]);
                DERMIS_DCHECK(isFinite(e.irradiance));
                if (isFinite(e.irradiance))
                    parts[task].push_back({at.p, cell, glm::max(e.irradiance, RGB(0)), at.ns,
                                           isFinite(e.albedo) ? e.albedo : RGB(0)});
                taskFocus[task] += dense;
            }
        }
    });
    std::vector<IrradianceSample> samples;
    for (size_t t = 0; t < tasks; ++t) {
        samples.insert(samples.end(), parts[t].begin(), parts[t].end());
        counters += taskCounters[t];
        *focusSamples += taskFocus[t];
    }
    return samples;
}

} // namespace

DipoleCache::DipoleCache(const World& world, const DipoleSettings& s,
                         const IrradianceFn& irradiance, uint64_t seed,
                         const std::function<bool(int instance)>& sampled,
                         const std::vector<Vec3>& focus)
    : maxSolidAngle_(std::clamp(s.maxSolidAngle, 1e-6f, 4 * kPi)) {
    const auto t0 = std::chrono::steady_clock::now();
    const int n = world.instanceCount();
    trees_.resize(n);
    scaleMaterials_.assign(n, -1);
    // Spacing per instance from its material's scale; widened together if the total is too big.
    std::vector<float> spacing(n, 0);
    double expected = 0;
    for (int i = 0; i < n; ++i) {
        const std::vector<int>& used = world.instanceMaterials(i);
        const auto scale = std::find_if(used.begin(), used.end(), sampled);
        if (scale == used.end()) continue;
        scaleMaterials_[i] = *scale;
        const MaterialDesc& mat = world.material(*scale);
        spacing[i] =
            std::max(s.sampleSpacingMm, 1e-4f) * std::max(mat.scattering.unitsPerMm, 1e-9f);
        const FocusGrid grid(focus, std::max(s.focusRadiusMm, 0.01f) *
                                        std::max(mat.scattering.unitsPerMm, 1e-9f));
        const double far = std::max(s.farSpacingFactor, 1.0f);
        double nearArea = 0, farArea = 0;
        for (size_t t = 0; t < world.triangleCount(i); ++t) {
            if (!sampled(world.triangleMaterial(i, uint32_t(t)))) continue;
            SurfaceHit centre;
            world.surfacePoint(i, uint32_t(t), 1.0f / 3, 1.0f / 3, &centre);
            const float area = world.triangleArea(i, uint32_t(t));
            if (!std::isfinite(area)) continue; // sampleInstance skips it too
            (grid.near(centre.p) ? nearArea : farArea) += area;
        }
        expected += (nearArea + farArea / (far * far)) / (double(spacing[i]) * spacing[i]);
    }
    const double limit = double(std::max<size_t>(s.maxSamples, 1));
    float widen = 1;
    if (expected > limit) {
        widen = float(std::sqrt(expected / limit));
        logMessage(LogLevel::Warning,
                   "irradiance cache: " + fmt("%.3g", expected) + // may exceed any integer type
                       " irradiance samples at the asked spacing exceed the limit of " +
                       std::to_string(s.maxSamples) + "; spacing widened " + std::to_string(widen) +
                       "x");
    }
    for (int i = 0; i < n; ++i) {
        if (spacing[i] <= 0) continue;
        spacing[i] *= widen;
        stats_.spacingUsed = std::max(stats_.spacingUsed, spacing[i]);
        const MaterialDesc& mat = world.material(scaleMaterials_[i]);
        const float unitsPerMm = std::max(mat.scattering.unitsPerMm, 1e-9f);
        const FocusGrid grid(focus, std::max(s.focusRadiusMm, 0.01f) * unitsPerMm);
        std::vector<IrradianceSample> samples =
            sampleInstance(world, i, spacing[i], spacing[i] * std::max(s.farSpacingFactor, 1.0f),
                           grid, sampled, irradiance, seed, stats_.counters, &stats_.focusSamples);
        stats_.samples += samples.size();
        if (!samples.empty()) trees_[i] = std::make_unique<IrradianceTree>(std::move(samples));
    }
    stats_.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

DipoleCache::~DipoleCache() = default;

RGB DipoleCache::radiantExitance(int instance, const Vec3& p, const MaterialDesc& mat,
                                 const RGB& albedo) const {
    if (!covers(instance)) return RGB(0);
    const DipoleProfile profile(dipoleMediumFromMaterial(mat, albedo));
    return trees_[instance]->radiantExitance(p, profile, maxSolidAngle_);
}

IrradianceTree::FarLight DipoleCache::farIrradiance(int instance, const Vec3& p, const Vec3& n,
                                                    const RadialProfile& profile,
                                                    float nearRadius) const {
    if (!covers(instance)) return {};
    return trees_[instance]->farIrradiance(p, n, profile, nearRadius, maxSolidAngle_);
}

} // namespace dermis
