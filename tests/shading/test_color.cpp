#include "shading/color.h"

#include <gtest/gtest.h>

using namespace dermis;

TEST(Color, ProjectConfigLoads) {
    EXPECT_NE(ColorManager::instance().configPath(), "");
    EXPECT_EQ(ColorManager::instance().canonicalName("sRGB"), "srgb_texture");
    EXPECT_TRUE(ColorManager::instance().isData("raw"));
    EXPECT_TRUE(ColorManager::instance().isSceneLinear("linear"));
}

TEST(Color, SrgbTextureLinearises) {
    Image img(2, 1, 3);
    img.pixels = {0.5f, 0.5f, 0.5f, 1.0f, 0.0f, 0.04045f};
    ASSERT_EQ(ColorManager::instance().toSceneLinear(img, "sRGB"), "");
    EXPECT_NEAR(img.pixels[0], 0.21404f, 1e-4f);
    EXPECT_NEAR(img.pixels[3], 1.0f, 1e-5f);
    EXPECT_NEAR(img.pixels[5], 0.04045f / 12.92f, 1e-4f);
}

TEST(Color, RawIsUntouchedAndAcescgConverts) {
    Image raw(1, 1, 3);
    raw.pixels = {0.3f, 0.6f, 0.9f};
    ASSERT_EQ(ColorManager::instance().toSceneLinear(raw, "raw"), "");
    EXPECT_EQ(raw.pixels[1], 0.6f);
    Image ap1(1, 1, 3);
    ap1.pixels = {1, 1, 1};
    ASSERT_EQ(ColorManager::instance().toSceneLinear(ap1, "ACEScg"), "");
    // White stays (nearly) white between primaries with the same white point.
    for (float v : ap1.pixels)
        EXPECT_NEAR(v, 1.0f, 2e-3f);
    Image red(1, 1, 3);
    red.pixels = {1, 0, 0};
    ASSERT_EQ(ColorManager::instance().toSceneLinear(red, "ACEScg"), "");
    EXPECT_GT(red.pixels[0], 1.5f); // AP1 red is outside Rec.709
}

TEST(Color, DisplayTransformIsSrgbAndClamped) {
    Image lin(3, 1, 3);
    lin.pixels = {0.21404f, 0.21404f, 0.21404f, 5.0f, -1.0f, NAN, 0, 0, 0};
    Image out;
    ASSERT_EQ(ColorManager::instance().toDisplay(lin, out), "");
    EXPECT_NEAR(out.pixels[0], 0.5f, 1e-3f);
    EXPECT_NEAR(out.pixels[3], 1.0f, 1e-5f);
    EXPECT_EQ(out.pixels[4], 0.0f);
    EXPECT_TRUE(std::isfinite(out.pixels[5]));
}

TEST(Color, BlackbodyIsWarmBelowAndCoolAboveDaylight) {
    const RGB warm = blackbodyColor(2700), day = blackbodyColor(6500), cool = blackbodyColor(12000);
    EXPECT_GT(warm.x, warm.z);
    EXPECT_LT(cool.x, cool.z);
    EXPECT_NEAR(day.x / day.z, 1.0f, 0.12f);
    EXPECT_NEAR(luminance(warm), 1.0f, 1e-4f);
    EXPECT_TRUE(isFinite(blackbodyColor(-5)));
}
