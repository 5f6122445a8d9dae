#include "core/math.h"
#include "core/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace dermis;

TEST(Metrics, RelMseFollowsItsDefinition) {
    Image ref(2, 1, 3, 0.5f), img(2, 1, 3, 0.5f);
    EXPECT_EQ(relMse(img, ref), 0.0);
    img.at(1, 0)[0] = 1.0f; // one channel of six off by 0.5 against 0.5
    EXPECT_NEAR(relMse(img, ref), (0.25 / (0.25 + 0.01)) / 6, 1e-9);
    // Masked out, the differing pixel no longer counts.
    EXPECT_EQ(relMse(img, ref, {1, 0}), 0.0);
    img.at(0, 0)[1] = std::nanf("");
    EXPECT_GT(relMse(img, ref), 1e10);
}

TEST(Metrics, RmseAndDifferenceImage) {
    Image a(2, 2, 1, 0.0f), b(2, 2, 1, 0.0f);
    b.at(0, 0)[0] = 2.0f;
    Image diff;
    EXPECT_NEAR(rmse(a, b, &diff), 1.0, 1e-12); // sqrt(4 / 4)
    EXPECT_EQ(diff.at(0, 0)[0], 2.0f);
    EXPECT_EQ(diff.at(1, 1)[0], 0.0f);
}

TEST(Math, FresnelDielectric) {
    // Normal incidence: ((n1 - n2) / (n1 + n2))^2, the same from either side.
    EXPECT_NEAR(fresnelDielectric(1, 1, 1.5f), 0.04f, 1e-6f);
    EXPECT_NEAR(fresnelDielectric(1, 1.5f, 1), 0.04f, 1e-6f);
    EXPECT_EQ(fresnelDielectric(0.5f, 1, 1), 0.0f);
    // Beyond the critical angle from inside: total internal reflection.
    EXPECT_EQ(fresnelDielectric(std::cos(1.0f), 1.5f, 1), 1.0f);
    EXPECT_NEAR(fresnelDielectric(0, 1, 1.5f), 1.0f, 1e-6f); // grazing
}
