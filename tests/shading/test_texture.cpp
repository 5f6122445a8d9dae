#include "shading/texture.h"

#include "core/image.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace dermis;
namespace fs = std::filesystem;

namespace {
std::string tmp(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("dermis-tex-" + std::to_string(::getpid()));
    fs::create_directories(d);
    return (d / name).string();
}
struct CacheEnv {
    CacheEnv() { setenv("DERMIS_TEXTURE_CACHE", tmp("cache").c_str(), 1); }
} cacheEnv;
} // namespace

TEST(Texture, SrgbPngIsLinearisedBeforeFiltering) {
    Image img(8, 8, 3, 0.5f);
    const std::string path = tmp("grey.png");
    ASSERT_EQ(writeImageAtomic(path, img, 8), "");
    TextureStore store;
    TextureRef ref;
    ref.path = path; // 8-bit: "auto" means sRGB
    const TextureHandle h = store.add(ref);
    ASSERT_TRUE(store.isValid(h));
    const Vec4 v = store.lookup(h, Vec2(0.5f), 0);
    EXPECT_NEAR(v.x, 0.2158f, 0.01f); // sRGB 128/255 -> linear
    TextureRef raw = ref;
    raw.colorSpace = "raw";
    const Vec4 r = store.lookup(store.add(raw), Vec2(0.5f), 0);
    EXPECT_NEAR(r.x, 128.0f / 255.0f, 0.01f);
}

TEST(Texture, MissingFileGivesFallbackAndAWarning) {
    TextureStore store;
    TextureRef ref;
    ref.path = tmp("does-not-exist.png");
    ref.fallback = Vec4(0.25f, 0.5f, 0.75f, 1);
    const TextureHandle h = store.add(ref);
    EXPECT_FALSE(store.isValid(h));
    EXPECT_EQ(store.lookup(h, Vec2(0.3f), 0), ref.fallback);
}

TEST(Texture, CorruptFileGivesFallback) {
    const std::string path = tmp("corrupt.png");
    {
        FILE* f = std::fopen(path.c_str(), "wb");
        std::fputs("\x89PNG\r\n\x1a\n this is not a png", f);
        std::fclose(f);
    }
    TextureStore store;
    TextureRef ref;
    ref.path = path;
    ref.fallback = Vec4(0.1f);
    const TextureHandle h = store.add(ref);
    const Vec4 v = store.lookup(h, Vec2(0.5f), 0);
    EXPECT_TRUE(std::isfinite(v.x));
    EXPECT_FALSE(store.isValid(h));
}

TEST(Texture, NaNTexelsAreReplaced) {
    Image img(4, 4, 3, 0.5f);
    for (float& p : img.pixels)
        p = NAN;
    const std::string path = tmp("nan.exr");
    ASSERT_EQ(writeImageAtomic(path, img, 32), "");
    TextureStore store;
    TextureRef ref;
    ref.path = path;
    ref.colorSpace = "raw";
    ref.fallback = Vec4(0, 0, 1, 1);
    const Vec4 v = store.lookup(store.add(ref), Vec2(0.5f), 0.1f);
    EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z));
}

TEST(Texture, UvTransformScalesRotatesTranslates) {
    TextureRef r;
    r.uvScale = Vec2(2, 3);
    r.uvRotation = kPi / 2;
    r.uvOffset = Vec2(0.1f, 0.2f);
    const Vec2 p = applyUvTransform(r, Vec2(1, 0));
    // (1,0) -> scale (2,0) -> rotate 90 deg (0,2) -> translate (0.1, 2.2)
    EXPECT_NEAR(p.x, 0.1f, 1e-5f);
    EXPECT_NEAR(p.y, 2.2f, 1e-5f);
}

TEST(Texture, FloatExrIsLinearAndMipmapFilteringAverages) {
    // A checkerboard of 8-texel squares: a wide footprint returns its mean, a
    // zero footprint at a square's centre its value.
    Image img(64, 64, 3);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            img.setRgb(x, y, Vec3(((x / 8 + y / 8) & 1) ? 1.0f : 0.0f));
    const std::string path = tmp("checker.exr");
    ASSERT_EQ(writeImageAtomic(path, img, 32), "");
    TextureStore store;
    TextureRef ref;
    ref.path = path;
    const TextureHandle h = store.add(ref);
    EXPECT_NEAR(store.lookup(h, Vec2(0.5f), 0.5f).x, 0.5f, 0.05f);
    const float sharp = store.lookup(h, Vec2(12.0f / 64, 12.0f / 64), 0).x;
    EXPECT_TRUE(sharp < 0.1f || sharp > 0.9f);
}

namespace {
// Four flat 3-channel maps of value `v`, as the wavelength-dependent normal set is read.
std::vector<TextureRef> flatSet(const std::string& stem, float v) {
    std::vector<TextureRef> refs;
    for (int i = 0; i < 4; ++i) {
        TextureRef r;
        r.path = tmp(stem + std::to_string(i) + ".exr");
        r.colorSpace = "raw";
        EXPECT_EQ(writeImageAtomic(r.path, Image(16, 16, 3, v), 32), "");
        refs.push_back(r);
    }
    return refs;
}
// A re-export: new texels and a modification time surely unlike the old one.
void rewrite(const std::string& path, float v) {
    const auto before = fs::last_write_time(path);
    ASSERT_EQ(writeImageAtomic(path, Image(16, 16, 3, v), 32), "");
    fs::last_write_time(path, before + std::chrono::seconds(2));
}
} // namespace

TEST(Texture, StoreKeptBetweenBuildsReadsAChangedFileAgain) {
    TextureStore store;
    TextureRef ref = flatSet("single", 0.25f)[0];
    const TextureHandle h = store.add(ref);
    EXPECT_EQ(store.add(ref), h); // unchanged file: the same entry
    rewrite(ref.path, 0.75f);
    const TextureHandle again = store.add(ref);
    EXPECT_NE(again, h);
    EXPECT_NEAR(store.lookup(again, Vec2(0.5f), 0).x, 0.75f, 1e-4f);
}

TEST(Texture, EndBuildReleasesThePackedSetsTheBuildNoLongerUsed) {
    TextureStore store;
    const std::vector<TextureRef> refs = flatSet("set", 0.25f);
    store.beginBuild();
    const TextureHandle first = store.addPacked(refs);
    ASSERT_GE(first, 0);
    EXPECT_EQ(store.endBuild(), 0u);
    const size_t oneSet = store.residentBytes();
    // 16x16 to 1x1, four 32-bit normals a texel: 341 texels.
    EXPECT_EQ(oneSet, size_t(341) * 4 * sizeof(uint32_t));
    EXPECT_EQ(store.packedBytes(first), oneSet);

    store.beginBuild(); // an edit that leaves the maps alone keeps the set
    EXPECT_EQ(store.addPacked(refs), first);
    EXPECT_EQ(store.endBuild(), 0u);

    rewrite(refs[2].path, -0.25f);
    store.beginBuild(); // one map re-exported: a new set, and the old one freed
    const TextureHandle second = store.addPacked(refs);
    ASSERT_GE(second, 0);
    EXPECT_NE(second, first);
    EXPECT_EQ(store.endBuild(), 1u);
    EXPECT_EQ(store.residentBytes(), oneSet);
    Vec3 v[4];
    ASSERT_TRUE(store.lookupPacked(second, Vec2(0.5f), 0, 0, 4, v));
    // The set keeps directions: the re-exported map now points away from the others.
    EXPECT_NEAR(v[2].x, -1 / std::sqrt(3.0f), 1e-4f);
    EXPECT_NEAR(v[1].x, 1 / std::sqrt(3.0f), 1e-4f);
    // The released handle stays in range and gives the fallback, never freed memory.
    EXPECT_FALSE(store.isValid(first));
    EXPECT_FALSE(store.lookupPacked(first, Vec2(0.5f), 0, 0, 4, v));

    store.beginBuild(); // a scene without the material frees the rest
    EXPECT_EQ(store.endBuild(), 1u);
    EXPECT_EQ(store.residentBytes(), 0u);
}

TEST(Texture, UntiledFileOverTheMemoryLimitIsRefusedBeforeItIsRead) {
    // The TextureSystem reads an untiled file whole (and builds its pyramid in memory): the
    // same limit as for any image read applies before it is opened.
    const std::string path = tmp("big-untiled.exr");
    ASSERT_EQ(writeImageAtomic(path, Image(64, 64, 3, 0.5f), 32), "");
    TextureRef ref;
    ref.path = path;
    ref.fallback = Vec4(0.1f, 0.2f, 0.3f, 1);
    const size_t before = imageMemoryLimit();
    setImageMemoryLimit(1024);
    TextureStore store;
    const TextureHandle refused = store.add(ref);
    setImageMemoryLimit(before);
    EXPECT_FALSE(store.isValid(refused));
    EXPECT_EQ(store.lookup(refused, Vec2(0.5f), 0), ref.fallback);
    TextureStore fresh;
    const TextureHandle read = fresh.add(ref);
    EXPECT_TRUE(fresh.isValid(read));
    EXPECT_NEAR(fresh.lookup(read, Vec2(0.5f), 0).x, 0.5f, 1e-4f);
}

TEST(Texture, HostileExrHeaderIsRefusedBeforeOpenExrReadsIt) {
    // An attribute name over OpenEXR's 31 characters: OpenEXR would read the rest of it as a
    // type and a size. The header walk refuses the file; the texture gives its fallback.
    const std::string path = tmp("long-name.exr");
    {
        std::ofstream f(path, std::ios::binary);
        f.write("\x76\x2f\x31\x01\x02\x00\x00\x00", 8);
        f << std::string(40, 'a') << '\0' << "string" << '\0';
        f.write("\x04\x00\x00\x00", 4);
        f << "abcd" << '\0';
    }
    TextureRef ref;
    ref.path = path;
    ref.fallback = Vec4(0, 0, 1, 1);
    TextureStore store;
    const TextureHandle h = store.add(ref);
    EXPECT_FALSE(store.isValid(h));
    EXPECT_EQ(store.lookup(h, Vec2(0.25f), 0.1f), ref.fallback);
}
