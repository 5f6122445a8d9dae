// The compact normal set (32 bits a normal) against the float pyramid it replaces.
#include "shading/packed_texture.h"

#include <gtest/gtest.h>

#include <random>

using namespace dermis;

namespace {
Vec3 randomDirection(std::mt19937& rng) {
    std::normal_distribution<float> g;
    for (;;) {
        const Vec3 v(g(rng), g(rng), g(rng));
        if (glm::length(v) > 1e-3f) return glm::normalize(v);
    }
}

// `normals` smooth unit fields (tangent-space-like, some below the horizon) on a w x h base.
std::vector<Image> smoothFields(int w, int h, int normals, uint32_t seed) {
    std::mt19937 rng(seed);
    std::vector<Image> fields;
    for (int m = 0; m < normals; ++m) {
        Image f(w, h, 3);
        const Vec3 a = randomDirection(rng), b = randomDirection(rng);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const float s = std::sin(0.37f * x + m) * std::cos(0.23f * y - m);
                const Vec3 n = Vec3(0, 0, 1) + 0.9f * s * a + 0.4f * std::cos(0.11f * (x + y)) * b;
                f.setRgb(x, y, safeNormalize(n, Vec3(0, 0, 1)));
            }
        fields.push_back(std::move(f));
    }
    return fields;
}

PackedTexture floatPyramid(const std::vector<Image>& fields, TextureWrap s, TextureWrap t) {
    Image base(fields[0].width, fields[0].height, int(3 * fields.size()));
    for (size_t m = 0; m < fields.size(); ++m)
        for (int y = 0; y < base.height; ++y)
            for (int x = 0; x < base.width; ++x)
                for (int c = 0; c < 3; ++c)
                    base.at(x, y)[3 * m + c] = fields[m].at(x, y)[c];
    return PackedTexture(std::move(base), s, t);
}

CompactNormalSet compactSet(const std::vector<Image>& fields, TextureWrap s, TextureWrap t) {
    CompactNormalSet set(fields[0].width, fields[0].height, int(fields.size()), s, t);
    for (size_t m = 0; m < fields.size(); ++m)
        EXPECT_TRUE(set.setNormal(int(m), fields[m]));
    return set;
}
} // namespace

TEST(CompactNormalSet, CodesAreWithinAHundredthOfADegree) {
    std::mt19937 rng(7);
    std::vector<Vec3> dirs;
    for (int i = 0; i < 1000000; ++i)
        dirs.push_back(randomDirection(rng));
    // The axes, the equator (where the hemispheres meet), the poles and near them.
    for (float a : {-1.0f, 0.0f, 1.0f})
        for (float b : {-1.0f, 0.0f, 1.0f})
            for (float c : {-1.0f, -1e-7f, 0.0f, 1e-7f, 1.0f})
                if (a != 0 || b != 0 || c != 0) dirs.push_back(glm::normalize(Vec3(a, b, c)));
    dirs.push_back(glm::normalize(Vec3(1e-6f, -1e-6f, -1.0f)));
    dirs.push_back(glm::normalize(Vec3(-1e-6f, -1e-6f, -1.0f)));
    double worst = 0;
    for (const Vec3& d : dirs) {
        const uint32_t code = encodeNormal(d);
        ASSERT_NE(code, kZeroNormalCode) << d.x << " " << d.y << " " << d.z;
        const Vec3 back = decodeNormal(code);
        ASSERT_NEAR(glm::length(back), 1.0f, 1e-6f);
        worst = std::max(worst, angleDeg(d, back));
        // Any length: a direction is a direction (the code may round the other way).
        worst = std::max(worst, angleDeg(d, decodeNormal(encodeNormal(d * 3e-20f))));
        worst = std::max(worst, angleDeg(d, decodeNormal(encodeNormal(d * 7e15f))));
    }
    EXPECT_LT(worst, 0.01) << "the issue's bound";
    std::printf("largest angle of %zu directions: %.5f degrees\n", dirs.size(), worst);
    // No direction: the zero code, decoded as the zero vector (the shading normal is used).
    const float nan = std::numeric_limits<float>::quiet_NaN(),
                inf = std::numeric_limits<float>::infinity();
    for (const Vec3& bad : {Vec3(0), Vec3(nan, 0, 1), Vec3(0, inf, 0), Vec3(1e-38f, 0, 0)})
        EXPECT_EQ(encodeNormal(bad), kZeroNormalCode);
    EXPECT_EQ(decodeNormal(kZeroNormalCode), Vec3(0));
}

TEST(CompactNormalSet, LookUpsFollowTheFloatPyramid) {
    const std::vector<Image> fields = smoothFields(67, 45, 4, 3); // odd sizes: uneven levels
    for (TextureWrap wrap :
         {TextureWrap::Repeat, TextureWrap::Clamp, TextureWrap::Mirror, TextureWrap::Black}) {
        const PackedTexture floats = floatPyramid(fields, wrap, TextureWrap::Repeat);
        const CompactNormalSet compact = compactSet(fields, wrap, TextureWrap::Repeat);
        std::mt19937 rng(11);
        std::uniform_real_distribution<float> st(-0.5f, 1.5f);
        double fineWorst = 0, coarseWorst = 0;
        for (int i = 0; i < 20000; ++i) {
            const Vec2 p(st(rng), st(rng));
            // Finest level, then across levels up to the 1x1 one.
            for (float width : {0.0f, 0.01f, 0.05f, 0.2f, 2.0f}) {
                float f[12];
                Vec3 v[4];
                floats.lookup(p, width, 0, 12, f);
                compact.lookup(p, width, 0, 4, v);
                for (int m = 0; m < 4; ++m) {
                    const Vec3 exact(f[3 * m], f[3 * m + 1], f[3 * m + 2]);
                    if (glm::length(exact) < 1e-3f) { // only outside a black border
                        EXPECT_LT(glm::length(v[m]), 1e-3f);
                        continue;
                    }
                    double& worst = width == 0 ? fineWorst : coarseWorst;
                    worst = std::max(worst, angleDeg(exact, v[m]));
                }
            }
            // A sub-range reads the same normals.
            Vec3 all[4], two[2];
            compact.lookup(p, 0.01f, 0, 4, all);
            compact.lookup(p, 0.01f, 1, 2, two);
            EXPECT_EQ(two[0], all[1]);
            EXPECT_EQ(two[1], all[2]);
            // One normal at a time (a path of its own: a lane per texel), across two levels,
            // reads the same to rounding.
            Vec3 blended[4];
            compact.lookup(p, 0.05f, 0, 4, blended);
            for (int m = 0; m < 4; ++m) {
                Vec3 one;
                compact.lookup(p, 0.05f, m, 1, &one);
                EXPECT_LT(glm::length(one - blended[m]), 1e-5f) << "normal " << m;
            }
        }
        // Unit texels at the finest level: only the encoding differs.
        EXPECT_LT(fineWorst, 0.01) << "wrap " << int(wrap);
        // Coarser levels average vectors into shorter ones that the compact set keeps as
        // directions only, so a blend between texels weighs them differently: 0.81 degrees at
        // most on these fields, whose coarse texels average directions up to 90 degrees apart.
        EXPECT_LT(coarseWorst, 1.0) << "wrap " << int(wrap);
        std::printf("wrap %d: largest angle from the float pyramid %.5f degrees at the finest "
                    "level, %.3f across levels\n",
                    int(wrap), fineWorst, coarseWorst);
    }
}

TEST(CompactNormalSet, DirectionsAllOverTheSphereReadBackThroughBothLookUps) {
    // Texels of independent random directions (both hemispheres, the equator between them),
    // read at their centres: one tap each, through the set's path and the one-normal path.
    const int w = 32, h = 24;
    std::mt19937 rng(13);
    std::vector<Image> fields(4, Image(w, h, 3));
    for (Image& f : fields)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                f.setRgb(x, y, randomDirection(rng));
    const CompactNormalSet compact = compactSet(fields, TextureWrap::Clamp, TextureWrap::Clamp);
    double worst = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Vec2 centre((x + 0.5f) / w, (y + 0.5f) / h);
            Vec3 all[4];
            compact.lookup(centre, 0, 0, 4, all);
            for (int m = 0; m < 4; ++m) {
                Vec3 one;
                compact.lookup(centre, 0, m, 1, &one);
                const Vec3 exact = fields[m].rgb(x, y);
                worst = std::max(
                    {worst, double(angleDeg(exact, all[m])), double(angleDeg(exact, one))});
                EXPECT_NEAR(glm::length(all[m]), 1.0f, 1e-5f);
            }
        }
    EXPECT_LT(worst, 0.01);
}

TEST(CompactNormalSet, TakesAThirdOfTheFloatPyramidsMemory) {
    const std::vector<Image> fields = smoothFields(64, 32, 4, 5);
    const PackedTexture floats = floatPyramid(fields, TextureWrap::Repeat, TextureWrap::Repeat);
    const CompactNormalSet compact = compactSet(fields, TextureWrap::Repeat, TextureWrap::Repeat);
    EXPECT_EQ(3 * compact.bytes(), floats.bytes());
    // 64x32, 32x16, ... 2x1, 1x1: 2731 texels of four 32-bit codes.
    EXPECT_EQ(compact.bytes(), size_t(2731) * 4 * 4);
}

TEST(CompactNormalSet, ZeroTexelsStayZeroAndWrongSizesAreRefused) {
    std::vector<Image> fields = smoothFields(16, 16, 1, 9);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 8; ++x)
            fields[0].setRgb(x, y, Vec3(0)); // the left half: no normal
    const CompactNormalSet set = compactSet(fields, TextureWrap::Clamp, TextureWrap::Clamp);
    Vec3 v;
    set.lookup(Vec2(0.1f, 0.5f), 0, 0, 1, &v);
    EXPECT_EQ(v, Vec3(0));
    set.lookup(Vec2(0.9f, 0.5f), 0, 0, 1, &v);
    EXPECT_NEAR(glm::length(v), 1.0f, 0.05f);
    CompactNormalSet other(16, 16, 2, TextureWrap::Clamp, TextureWrap::Clamp);
    EXPECT_FALSE(other.setNormal(0, Image(15, 16, 3)));
    EXPECT_FALSE(other.setNormal(0, Image(16, 16, 2)));
    EXPECT_FALSE(other.setNormal(2, fields[0]));
    EXPECT_TRUE(other.setNormal(1, fields[0]));
}
