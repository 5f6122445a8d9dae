#include "core/rng.h"
#include "core/sampling.h"

#include <gtest/gtest.h>

using namespace dermis;

TEST(Sampling, CosineHemisphereIsUnitAndUpward) {
    Rng rng(3, 4);
    double meanCos = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        const Vec3 d = sampleCosineHemisphere(Vec2(rng.next(), rng.next()));
        EXPECT_NEAR(glm::length(d), 1.0f, 1e-4f);
        EXPECT_GE(d.z, 0.0f);
        meanCos += d.z;
    }
    // E[cos] under cos/pi = 2/3.
    EXPECT_NEAR(meanCos / n, 2.0 / 3.0, 3e-3);
}

TEST(Sampling, ConeSamplesStayInsideTheCone) {
    Rng rng(5, 6);
    const float cosMax = std::cos(0.2f);
    for (int i = 0; i < 10000; ++i) {
        const Vec3 d = sampleUniformCone(Vec2(rng.next(), rng.next()), cosMax);
        EXPECT_GE(d.z, cosMax - 1e-6f);
    }
}

TEST(Sampling, Distribution1DMatchesItsWeights) {
    const std::vector<float> w = {1, 0, 3, 6};
    Distribution1D d(w);
    Rng rng(7, 8);
    std::vector<int> counts(4, 0);
    const int n = 100000;
    for (int i = 0; i < n; ++i) {
        float pdf;
        int bin;
        const float x = d.sample(rng.next(), &pdf, &bin);
        EXPECT_GE(x, 0.0f);
        EXPECT_LT(x, 1.0f);
        EXPECT_EQ(bin, std::min(int(x * 4), 3));
        EXPECT_NEAR(pdf, d.pdf(x), 1e-5f);
        counts[bin]++;
    }
    EXPECT_EQ(counts[1], 0);
    EXPECT_NEAR(counts[0] / double(n), 0.1, 0.01);
    EXPECT_NEAR(counts[3] / double(n), 0.6, 0.01);
}

TEST(Sampling, DistributionSurvivesNaNAndZeroWeights) {
    Distribution1D zero(std::vector<float>{0, 0, 0});
    float pdf;
    const float x = zero.sample(0.5f, &pdf, nullptr);
    EXPECT_TRUE(std::isfinite(x));
    EXPECT_GT(pdf, 0);
    Distribution1D nan(std::vector<float>{NAN, 1, INFINITY, -2});
    int bin;
    for (float u : {0.0f, 0.3f, 0.999f}) {
        nan.sample(u, &pdf, &bin);
        EXPECT_EQ(bin, 1);
    }
}

TEST(Sampling, Distribution2DPdfIntegratesToOne) {
    const int w = 8, h = 4;
    std::vector<float> f(w * h);
    for (int i = 0; i < w * h; ++i)
        f[i] = float(i % 5) + 0.5f;
    Distribution2D d(f, w, h);
    double integral = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            integral += d.pdf(Vec2((x + 0.5f) / w, (y + 0.5f) / h)) / (w * h);
    EXPECT_NEAR(integral, 1.0, 1e-4);
    Rng rng(1, 1);
    for (int i = 0; i < 1000; ++i) {
        float pdf;
        const Vec2 p = d.sample(Vec2(rng.next(), rng.next()), &pdf);
        EXPECT_NEAR(pdf, d.pdf(p), 1e-3f * pdf);
    }
}
