#include "core/math.h"
#include "core/rng.h"

#include <gtest/gtest.h>

using namespace dermis;

TEST(Math, SafeNormalizeFallsBackOnDegenerateInput) {
    const Vec3 fb(0, 0, 1);
    EXPECT_EQ(safeNormalize(Vec3(0), fb), fb);
    EXPECT_EQ(safeNormalize(Vec3(NAN, 0, 0), fb), fb);
    EXPECT_EQ(safeNormalize(Vec3(INFINITY, 0, 0), fb), fb);
    EXPECT_NEAR(glm::length(safeNormalize(Vec3(3, 4, 0), fb)), 1.0f, 1e-6f);
}

TEST(Math, FrameIsOrthonormalForAllNormals) {
    Rng rng(1, 2);
    for (int i = 0; i < 10000; ++i) {
        Vec3 n(rng.next() * 2 - 1, rng.next() * 2 - 1, rng.next() * 2 - 1);
        if (i == 0) n = Vec3(0, 0, -1);
        if (i == 1) n = Vec3(0, 0, 1);
        n = safeNormalize(n, Vec3(0, 0, 1));
        const Frame f(n);
        EXPECT_NEAR(glm::dot(f.t, f.b), 0, 1e-5f);
        EXPECT_NEAR(glm::dot(f.t, f.n), 0, 1e-5f);
        EXPECT_NEAR(glm::length(f.t), 1, 1e-5f);
        EXPECT_NEAR(glm::length(f.b), 1, 1e-5f);
        const Vec3 v(0.3f, -0.2f, 0.9f);
        const Vec3 back = f.toLocal(f.toWorld(v));
        EXPECT_NEAR(glm::length(back - v), 0, 1e-5f);
    }
}

TEST(Math, NextFloatMovesOneUlp) {
    EXPECT_GT(nextFloatUp(1.0f), 1.0f);
    EXPECT_LT(nextFloatDown(1.0f), 1.0f);
    EXPECT_EQ(nextFloatUp(nextFloatDown(1.0f)), 1.0f);
    EXPECT_GT(nextFloatUp(-0.0f), 0.0f);
    EXPECT_LT(nextFloatDown(0.0f), 0.0f);
}

TEST(Math, OffsetRayOriginLeavesTheErrorBox) {
    // Across scales the offset point is outside the error box, on the chosen side.
    for (float scale : {1e-4f, 1e-2f, 1.0f, 1e2f, 1e4f}) {
        const Vec3 p(scale * 0.37f, scale * 1.3f, -scale * 0.77f);
        const Vec3 err = gammaBound(7) * glm::abs(p) * 3.0f;
        const Vec3 n = glm::normalize(Vec3(0.2f, 0.9f, -0.4f));
        const Vec3 up = offsetRayOrigin(p, err, n, n);
        const Vec3 down = offsetRayOrigin(p, err, n, -n);
        EXPECT_GT(glm::dot(up - p, n), 0) << scale;
        EXPECT_LT(glm::dot(down - p, n), 0) << scale;
        EXPECT_GE(glm::dot(glm::abs(up - p), Vec3(1)), glm::dot(glm::abs(n), err) * 0.99f) << scale;
    }
}

TEST(Math, TransformErrorBoundCoversRounding) {
    Mat4 m(1);
    m[0][0] = 1e3f;
    m[3] = Vec4(1e4f, -3e3f, 7.0f, 1);
    const Vec3 p(0.1f, 0.2f, 0.3f);
    Vec3 err;
    const Vec3 r = transformPointWithError(m, p, Vec3(0), &err);
    const glm::dvec3 exact(1e3 * 0.1 + 1e4, 0.2 - 3e3, 0.3 + 7.0);
    for (int i = 0; i < 3; ++i)
        EXPECT_LE(std::abs(double(r[i]) - exact[i]),
                  double(err[i]) + 1e-3 * std::abs(exact[i]) * 1e-4);
    EXPECT_GT(err.x, 0);
}

TEST(Math, AffineAndFiniteChecks) {
    Mat4 m(1);
    EXPECT_TRUE(isAffine(m));
    EXPECT_TRUE(isFinite(m));
    m[0][3] = 0.5f; // projective
    EXPECT_FALSE(isAffine(m));
    m = Mat4(1);
    m[2][1] = NAN;
    EXPECT_FALSE(isFinite(m));
}

TEST(Rng, StreamDependsOnlyOnPixelAndSample) {
    Rng a = pixelSampleRng(42, 10, 20, 3), b = pixelSampleRng(42, 10, 20, 3),
        c = pixelSampleRng(42, 10, 20, 4);
    bool differs = false;
    for (int i = 0; i < 100; ++i) {
        const float x = a.next(), y = b.next(), z = c.next();
        EXPECT_EQ(x, y);
        EXPECT_GE(x, 0.0f);
        EXPECT_LT(x, 1.0f);
        differs = differs || x != z;
    }
    EXPECT_TRUE(differs);
}
