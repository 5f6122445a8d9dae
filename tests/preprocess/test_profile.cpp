// The synthetic convolution route and the chart-aware blur under it.
#include "preprocess/filter.h"
#include "preprocess/profile.h"
#include "preprocess_test_util.h"

using namespace dermis;
using namespace dermis::test;

namespace {

// Gaussian bumps of 2-4 texels on a flat patch, at fixed pseudo-random places.
Image bumpyPatch(int w, int h) {
    struct Bump {
        float x, y, s, a;
    };
    std::vector<Bump> bumps;
    uint32_t state = 12345u;
    auto next = [&]() {
        state = state * 1664525u + 1013904223u;
        return float(state >> 8) / float(1u << 24);
    };
    for (int i = 0; i < 60; ++i)
        bumps.push_back({next() * w, next() * h, 2.0f + 2.0f * next(), (next() - 0.5f) * 6.0f});
    Image n(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float hx = 0, hy = 0;
            for (const Bump& b : bumps) {
                const float dx = x - b.x, dy = y - b.y;
                const float g = b.a * std::exp(-(dx * dx + dy * dy) / (2 * b.s * b.s));
                hx += -dx / (b.s * b.s) * g;
                hy += -dy / (b.s * b.s) * g;
            }
            n.setRgb(x, y, glm::normalize(Vec3(-hx, -hy, 1.0f)));
        }
    return n;
}

Vec3 meanNormal(const Image& n) {
    Vec3 s(0);
    for (int y = 0; y < n.height; ++y)
        for (int x = 0; x < n.width; ++x)
            s += n.rgb(x, y);
    return glm::normalize(s);
}

// Mean angle to the field's own mean direction: how much detail is left.
double roughness(const Image& n) {
    const Vec3 m = meanNormal(n);
    double sum = 0;
    for (int y = 0; y < n.height; ++y)
        for (int x = 0; x < n.width; ++x)
            sum += angleDeg(n.rgb(x, y), m);
    return sum / (n.width * n.height);
}

ChannelNormals convolve(const Image& n, const ChartMap* charts, float texelMm) {
    ChannelNormals out;
    std::vector<std::string> errors;
    EXPECT_TRUE(convolveWithProfile(n, charts, texelMm, skinProfile(), out, errors));
    for (const std::string& e : errors)
        ADD_FAILURE() << e;
    for (const Image& img : out.normal)
        EXPECT_FALSE(hasNonFinite(img));
    return out;
}

} // namespace

TEST(Profile, SkinProfileWeightsSumToOnePerChannel) {
    RGB sum(0);
    for (const GaussianTerm& t : skinProfile())
        sum += t.weight;
    EXPECT_NEAR(sum.x, 1.0f, 1e-5f);
    EXPECT_NEAR(sum.y, 1.0f, 1e-5f);
    EXPECT_NEAR(sum.z, 1.0f, 1e-5f);
    EXPECT_EQ(skinProfile().size(), 6u);
}

TEST(Filter, GaussianKernelIsNormalisedWithTheRightVariance) {
    for (float sigma : {0.3f, 1.0f, 3.0f, 10.0f}) {
        const std::vector<float> k = gaussianKernel(sigma);
        double sum = k[0], var = 0;
        for (size_t j = 1; j < k.size(); ++j) {
            sum += 2 * k[j];
            var += 2 * double(j * j) * k[j];
        }
        EXPECT_NEAR(sum, 1.0, 1e-6);
        // Integrating over texels adds a box's variance of 1/12 (Sheppard; for sigma >~ 1).
        if (sigma >= 1.0f)
            EXPECT_NEAR(var, sigma * sigma + 1.0 / 12.0, 0.01 * sigma * sigma) << sigma;
        else
            EXPECT_LT(var, sigma * sigma + 1.0 / 12.0);
    }
    EXPECT_EQ(gaussianKernel(0.0f), std::vector<float>{1.0f});
    EXPECT_EQ(gaussianKernel(std::nanf("")), std::vector<float>{1.0f});
    EXPECT_EQ(gaussianKernel(1e6f, 50).size(), 51u);
}

TEST(Filter, NormalisedBlurKeepsAConstantFieldAndSkipsHoles) {
    Image n(20, 10, 3);
    const Vec3 v = glm::normalize(Vec3(0.3f, -0.2f, 1.0f));
    for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 20; ++x)
            n.setRgb(x, y, (x + y) % 3 == 0 ? Vec3(0) : v);
    std::vector<float> coverage;
    const Image b = blurPerChart(n, nullptr, 2.5f, &coverage);
    for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 20; ++x) {
            EXPECT_LT(glm::length(b.rgb(x, y) - v), 1e-5f);
            EXPECT_GT(coverage[y * 20 + x], 0.0f);
        }
}

TEST(Profile, RedSmootherThanGreenSmootherThanBlue) {
    const Image n = bumpyPatch(128, 128);
    const ChannelNormals c = convolve(n, nullptr, 0.05f);
    const double r = roughness(c.normal[0]), g = roughness(c.normal[1]), b = roughness(c.normal[2]),
                 in = roughness(n);
    EXPECT_LT(r, g);
    EXPECT_LT(g, b);
    EXPECT_LT(b, in);
    EXPECT_GT(r, 0.0);
    // Bounded change: blurring never tilts a normal past the input's steepest
    // tilt, and the mean direction is kept.
    double maxTilt = 0;
    for (int y = 0; y < n.height; ++y)
        for (int x = 0; x < n.width; ++x)
            maxTilt = std::max(maxTilt, angleDeg(n.rgb(x, y), Vec3(0, 0, 1)));
    for (int k = 0; k < 3; ++k) {
        EXPECT_LT(angleDeg(meanNormal(c.normal[k]), meanNormal(n)), 0.5);
        for (int y = 0; y < n.height; ++y)
            for (int x = 0; x < n.width; ++x) {
                EXPECT_LE(angleDeg(c.normal[k].rgb(x, y), Vec3(0, 0, 1)), maxTilt + 1e-3);
                EXPECT_NEAR(glm::length(c.normal[k].rgb(x, y)), 1.0f, 1e-5f);
            }
    }
    EXPECT_GT(c.meanChangeDeg[0], c.meanChangeDeg[1]);
    EXPECT_GT(c.meanChangeDeg[1], c.meanChangeDeg[2]);
    EXPECT_GT(c.angleRB, c.angleGB);
    // Coarser texels keep more detail in every channel: the profile is in mm.
    const ChannelNormals coarse = convolve(n, nullptr, 0.2f);
    EXPECT_GT(roughness(coarse.normal[0]), r);
}

TEST(Profile, FlatPatchStaysFlat) {
    const Vec3 v = glm::normalize(Vec3(0.2f, 0.1f, 1.0f));
    const Image n(32, 32, 3);
    Image flat = n;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x)
            flat.setRgb(x, y, v);
    const ChannelNormals c = convolve(flat, nullptr, 0.1f);
    for (int k = 0; k < 3; ++k)
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x)
                EXPECT_LT(angleDeg(c.normal[k].rgb(x, y), v), 1e-2);
}

TEST(Profile, ChartsDoNotBleedAndEmptyTexelsPassThrough) {
    const int w = 64, h = 32;
    const Vec3 a = glm::normalize(Vec3(1, 0, 1)), b = glm::normalize(Vec3(-1, 0.3f, 1));
    Image n(w, h, 3);
    ChartMap charts;
    charts.width = w;
    charts.height = h;
    charts.ids.resize(w * h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int id = x < 30 ? 0 : x < 34 ? -1 : 7;
            charts.ids[y * w + x] = id;
            n.setRgb(x, y, id == 0 ? a : id == 7 ? b : Vec3(0.25f, 0.5f, 0.0f));
        }
    n.setRgb(31, 3, Vec3(std::nanf("")));
    const ChannelNormals c = convolve(n, &charts, 0.05f);
    for (int k = 0; k < 3; ++k)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const int id = charts.at(x, y);
                const Vec3 got = c.normal[k].rgb(x, y);
                const Vec3 expected = id == 0             ? a
                                      : id == 7           ? b
                                      : x == 31 && y == 3 ? Vec3(0, 0, 1)
                                                          : Vec3(0.25f, 0.5f, 0.0f);
                // Chart texels are renormalised sums; empty ones must be bit-exact.
                if (id < 0) {
                    EXPECT_EQ(got, expected);
                } else {
                    EXPECT_LT(angleDeg(got, expected), 1e-2);
                }
            }
    // Without charts red does bleed across the seam: the test above can fail.
    const ChannelNormals bled = convolve(n, nullptr, 0.05f);
    EXPECT_GT(angleDeg(bled.normal[0].rgb(29, 16), a), 5.0);
}

TEST(Profile, HolesAndNaNGiveNoNaN) {
    Image n = bumpyPatch(48, 40);
    for (int i = 0; i < 48; i += 5) {
        n.setRgb(i, i % 40, Vec3(std::nanf("")));
        n.setRgb((i * 7) % 48, (i * 3) % 40, Vec3(0));
        n.setRgb((i * 11) % 48, (i * 5) % 40, Vec3(std::numeric_limits<float>::infinity()));
    }
    const ChannelNormals c = convolve(n, nullptr, 0.07f);
    for (int k = 0; k < 3; ++k)
        for (int y = 0; y < 40; ++y)
            for (int x = 0; x < 48; ++x)
                EXPECT_NEAR(glm::length(c.normal[k].rgb(x, y)), 1.0f, 1e-5f);
    EXPECT_GT(c.holeFraction, 0.0);
}

TEST(Profile, RejectsBadInput) {
    ChannelNormals out;
    std::vector<std::string> errors;
    EXPECT_FALSE(convolveWithProfile(Image(8, 8, 3), nullptr, 0.0f, skinProfile(), out, errors));
    EXPECT_FALSE(convolveWithProfile(Image(8, 8, 1), nullptr, 0.1f, skinProfile(), out, errors));
    ChartMap charts;
    charts.width = 4;
    charts.height = 4;
    charts.ids.assign(16, 0);
    EXPECT_FALSE(convolveWithProfile(Image(8, 8, 3), &charts, 0.1f, skinProfile(), out, errors));
    EXPECT_FALSE(convolveWithProfile(Image(8, 8, 3), nullptr, 0.1f, {}, out, errors));
    EXPECT_EQ(errors.size(), 4u);
}
