// Low-frequency fusion (Nehab et al. 2005) on synthetic normal maps.
#include "preprocess/fusion.h"
#include "preprocess_test_util.h"

using namespace dermis;
using namespace dermis::test;

namespace {

constexpr int kW = 128, kH = 128;

// Rotation by `angle` radians about a unit `axis` (Rodrigues).
Vec3 rotate(const Vec3& v, const Vec3& axis, float angle) {
    return v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) +
           axis * glm::dot(axis, v) * (1.0f - std::cos(angle));
}

// The true surface: a gentle dome (low frequencies) with bumps of period 8 texels.
Vec3 baseNormal(int x, int y) {
    return glm::normalize(
        Vec3(0.25f * std::sin(2 * kPi * x / kW), 0.2f * std::cos(2 * kPi * y / kH), 1.0f));
}
Vec3 trueNormal(int x, int y) {
    const Vec3 base = baseNormal(x, y);
    const Vec3 bump = bumpyPlaneNormal(float(x), float(y), 0.25f, 8.0f); // about 11 degrees
    return glm::normalize(Frame(base).toWorld(bump));
}

// Occlusion-like drift: a rotation slowly varying across the map, up to 8 degrees.
Vec3 drift(int x, int y, const Vec3& n) {
    const float angle =
        glm::radians(8.0f) * std::sin(kPi * (x + 0.5f) / kW) * std::cos(kPi * y / (2.0f * kH));
    const Vec3 axis = glm::normalize(Vec3(std::cos(0.01f * y), std::sin(0.01f * x), 0.0f));
    return glm::normalize(rotate(n, axis, angle));
}

Image field(const std::function<Vec3(int, int)>& f, int w = kW, int h = kH) {
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            img.setRgb(x, y, f(x, y));
    return img;
}

FusionResult fuse(const Image& measured, const Image& mesh, const ChartMap* charts, float sigma) {
    FusionParams params;
    params.sigma = sigma;
    FusionResult r;
    std::vector<std::string> errors;
    EXPECT_TRUE(fuseLowFrequency(measured, mesh, charts, params, r, errors));
    for (const std::string& e : errors)
        ADD_FAILURE() << e;
    EXPECT_FALSE(hasNonFinite(r.normal));
    return r;
}

double meanAngleTo(const Image& a, const std::function<Vec3(int, int)>& truth) {
    return compareFields(a,
                         [&](int x, int y, Vec3& t) {
                             t = truth(x, y);
                             return true;
                         })
        .mean;
}

} // namespace

TEST(Fusion, RotateLikeTakesFromToTo) {
    const Vec3 from = glm::normalize(Vec3(0.2f, 0.1f, 1.0f)),
               to = glm::normalize(Vec3(-0.3f, 0.4f, 1.0f));
    EXPECT_LT(angleDeg(rotateLike(from, to, from), to), 1e-3);
    // A rotation keeps angles: v at a fixed angle from `from` ends at that angle from `to`.
    const Vec3 v = glm::normalize(Vec3(0.5f, -0.5f, 1.0f));
    EXPECT_NEAR(angleDeg(rotateLike(from, to, v), to), angleDeg(v, from), 1e-3);
    EXPECT_EQ(rotateLike(from, from, v), v);
    EXPECT_EQ(rotateLike(from, -from, v), v); // undefined axis: left alone
}

TEST(Fusion, RemovesLowFrequencyDrift) {
    const Image truth = field(trueNormal);
    const Image measured = field([](int x, int y) { return drift(x, y, trueNormal(x, y)); });
    const Image mesh = field(baseNormal); // the mesh has the dome, not the bumps
    const double before = meanAngleTo(measured, trueNormal);
    EXPECT_GT(before, 2.5);
    const FusionResult r = fuse(measured, mesh, nullptr, 6.0f);
    const double after = meanAngleTo(r.normal, trueNormal);
    EXPECT_LT(after, 0.5) << "drift " << before << " degrees before fusion";
    EXPECT_GT(r.meanCorrectionDeg, 2.0);
    EXPECT_EQ(r.fallbackFraction, 0.0);
}

TEST(Fusion, WithoutDriftKeepsHighFrequencies) {
    const Image truth = field(trueNormal);
    // The mesh equal to the map: nothing to change.
    const FusionResult same = fuse(truth, truth, nullptr, 6.0f);
    EXPECT_LT(meanAngleTo(same.normal, trueNormal), 1e-2);
    // The mesh with the same low frequencies but none of the bumps: the bumps survive.
    const FusionResult r = fuse(truth, field(baseNormal), nullptr, 6.0f);
    EXPECT_LT(meanAngleTo(r.normal, trueNormal), 0.5);
    double detailIn = 0, detailOut = 0;
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x) {
            detailIn += angleDeg(truth.rgb(x, y), baseNormal(x, y));
            detailOut += angleDeg(r.normal.rgb(x, y), baseNormal(x, y));
        }
    EXPECT_NEAR(detailOut / detailIn, 1.0, 0.05);
}

TEST(Fusion, ChartsDoNotBleed) {
    const int w = 64, h = 48;
    const Vec3 a = glm::normalize(Vec3(0.8f, 0, 1)), b = glm::normalize(Vec3(-0.6f, 0.5f, 1));
    ChartMap charts;
    charts.width = w;
    charts.height = h;
    charts.ids.resize(w * h);
    auto idAt = [](int x, int) { return x < 30 ? 0 : x < 33 ? -1 : 1; };
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            charts.ids[y * w + x] = idAt(x, y);
    // Mesh: constant per chart; measured: the mesh under a different drift in each chart.
    const Image mesh = field([&](int x, int y) { return idAt(x, y) == 0 ? a : b; }, w, h);
    Image measured = field(
        [&](int x, int y) {
            const int id = idAt(x, y);
            if (id < 0) return Vec3(0.1f, 0.2f, 0.3f);
            return id == 0 ? rotate(a, Vec3(0, 1, 0), glm::radians(5.0f))
                           : rotate(b, Vec3(1, 0, 0), glm::radians(-6.0f));
        },
        w, h);
    measured.setRgb(31, 7, Vec3(std::nanf("")));
    const FusionResult r = fuse(measured, mesh, &charts, 4.0f);
    double worst = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int id = idAt(x, y);
            if (id < 0) {
                EXPECT_EQ(r.normal.rgb(x, y),
                          x == 31 && y == 7 ? Vec3(0, 0, 1) : Vec3(0.1f, 0.2f, 0.3f));
                continue;
            }
            worst = std::max(worst, angleDeg(r.normal.rgb(x, y), id == 0 ? a : b));
        }
    EXPECT_LT(worst, 0.05);
    EXPECT_NEAR(r.emptyFraction, 3.0 / w, 1e-9);
    // Without charts the seam region is wrong: the check above has teeth.
    const FusionResult bled = fuse(measured, mesh, nullptr, 4.0f);
    EXPECT_GT(angleDeg(bled.normal.rgb(28, 20), a), 2.0);
}

TEST(Fusion, HolesAndNaNInInputsGiveNoNaN) {
    Image measured = field(trueNormal), mesh = field(baseNormal);
    for (int i = 0; i < kW; i += 3) {
        measured.setRgb(i, (i * 5) % kH, Vec3(std::nanf("")));
        measured.setRgb((i * 7) % kW, i, Vec3(0));
        mesh.setRgb((i * 3) % kW, (i * 11) % kH, Vec3(std::nanf("")));
        mesh.setRgb(i, i, Vec3(std::numeric_limits<float>::infinity(), 0, 0));
    }
    const FusionResult r = fuse(measured, mesh, nullptr, 5.0f);
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            EXPECT_NEAR(glm::length(r.normal.rgb(x, y)), 1.0f, 1e-5f);
    EXPECT_GT(r.fallbackFraction, 0.0);
}

TEST(Fusion, RejectsBadInput) {
    FusionResult r;
    std::vector<std::string> errors;
    FusionParams params;
    EXPECT_FALSE(fuseLowFrequency(Image(8, 8, 3), Image(8, 4, 3), nullptr, params, r, errors));
    params.sigma = 0.0f;
    EXPECT_FALSE(fuseLowFrequency(Image(8, 8, 3), Image(8, 8, 3), nullptr, params, r, errors));
    params.sigma = 2.0f;
    EXPECT_FALSE(fuseLowFrequency(Image(8, 8, 1), Image(8, 8, 3), nullptr, params, r, errors));
    EXPECT_EQ(errors.size(), 3u);
}
