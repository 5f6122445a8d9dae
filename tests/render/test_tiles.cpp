// Tiles of a frame (render/film.h's tileWindow, RenderSettings::crop) and their merge
// (render/tile_file.h): merged tiles are bit for bit the image one process renders, in every
// AOV and every mode (the set-up passes of the dipole and the hybrid included), and a merge
// refuses tiles that do not make one frame.
#include "render/tile_file.h"

#include "../common/render_helpers.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

using namespace dermis;
using namespace dermis::test;
namespace fs = std::filesystem;

namespace {

const std::vector<Aov> kAllAovs{Aov::Color,  Aov::Albedo,     Aov::Normal,    Aov::Depth,
                                Aov::PrimId, Aov::InstanceId, Aov::ElementId, Aov::Uv};

// A ball of skin 10 mm across in front of a grey wall, a sun and a dome: every AOV has
// something in it, and the wall's edge is in the picture.
SceneDesc ballScene() {
    SceneDesc s;
    MaterialDesc m = MaterialDesc::defaultSkin();
    m.scattering.unitsPerMm = 1;
    addMesh(s, makeSphere(5, 24, 12), Mat4(1), addMaterial(s, m), 1);
    MeshDesc wall = makeBox(1, true);
    for (Vec3& p : wall.positions)
        p *= Vec3(7, 7, 0.5f);
    addMesh(s, wall, glm::translate(Mat4(1), Vec3(2, 0, -8)), addMaterial(s, lambert(RGB(0.5f))),
            2);
    s.lights.push_back(distantLight(Vec3(1, 1, 2), 2));
    s.lights.push_back(uniformDome());
    return s;
}

RenderSettings ballSettings(ShadingMode mode) {
    RenderSettings rs;
    rs.width = 37; // not a multiple of the tile grid: uneven tiles
    rs.height = 29;
    rs.samplesPerPixel = 5; // passes of 1, 1, 2, 1 samples
    rs.maxDepth = 6;
    rs.shading.mode = mode;
    return rs;
}

const CameraDesc kBallCamera = lookAtCamera(Vec3(0, 0, 30), Vec3(0), 30);

bool sameBits(const Image& a, const Image& b) {
    return a.width == b.width && a.height == b.height && a.channels == b.channels &&
           std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

// The whole image's pixels in `window`.
Image cropOf(const Image& img, const PixelWindow& w) {
    Image out(w.width(), w.height(), img.channels);
    for (int y = 0; y < w.height(); ++y)
        std::memcpy(out.at(0, y), img.at(w.x0, w.y0 + y), sizeof(float) * w.width() * img.channels);
    return out;
}

TileHeader headerFor(const RenderSettings& rs, int index, int count, const std::string& key) {
    TileHeader h;
    h.imageWidth = rs.width;
    h.imageHeight = rs.height;
    h.window = tileWindow(index, count, rs.width, rs.height);
    h.tileIndex = index;
    h.tileCount = count;
    h.samplesPerPixel = rs.samplesPerPixel;
    h.seed = rs.seed;
    h.jobKey = key;
    h.jobText = describeSettings(rs);
    h.aovs = kAllAovs;
    return h;
}

// Tiles 0..count-1 of the ball in `mode`, written to `dir`; returns their paths.
std::vector<std::string> renderTiles(const std::string& dir, ShadingMode mode, int count,
                                     const std::string& key = "0123456789abcdef") {
    std::vector<std::string> paths;
    const SceneDesc s = ballScene();
    for (int i = 0; i < count; ++i) {
        RenderSettings rs = ballSettings(mode);
        rs.crop = tileWindow(i, count, rs.width, rs.height);
        const Rendered r = render(s, kBallCamera, rs);
        paths.push_back(dir + "/tile-" + std::to_string(i) + ".exr");
        EXPECT_EQ(writeTile(r.renderer->film(), headerFor(rs, i, count, key), paths.back()), "");
    }
    return paths;
}

} // namespace

TEST(Tiles, GridCoversTheImageOnceWithNearlySquareTiles) {
    for (const auto& [count, w, h] :
         {std::tuple{16, 1024, 1024}, {6, 37, 29}, {7, 50, 20}, {1, 3, 2}, {12, 5, 4}}) {
        std::vector<int> covered(size_t(w) * h, 0);
        for (int i = 0; i < count; ++i) {
            const PixelWindow t = tileWindow(i, count, w, h);
            ASSERT_FALSE(t.empty()) << i << " of " << count;
            for (int y = t.y0; y < t.y1; ++y)
                for (int x = t.x0; x < t.x1; ++x)
                    ++covered[size_t(y) * w + x];
        }
        for (int c : covered)
            ASSERT_EQ(c, 1) << count << " tiles of " << w << "x" << h;
    }
    EXPECT_TRUE(tileWindow(5, 16, 1024, 1024) == (PixelWindow{256, 256, 512, 512})); // 4 x 4
    EXPECT_TRUE(tileWindow(1, 8, 100, 100) == (PixelWindow{50, 0, 100, 25}));        // 2 x 4
    EXPECT_TRUE(tileWindow(16, 16, 64, 64).empty());
    EXPECT_TRUE(tileWindow(-1, 16, 64, 64).empty());
    EXPECT_TRUE(tileWindow(0, 9, 2, 64).empty()); // 3 columns in a 2-pixel-wide image
}

// Each tile's film is the whole render's pixels in its window, to the bit, in every AOV: in
// the fast mode and in the two whose set-up passes look at the whole image.
TEST(Tiles, CroppedRenderIsTheWholeRenderBitForBit) {
    const SceneDesc s = ballScene();
    for (ShadingMode mode : {ShadingMode::Wavelength, ShadingMode::Hybrid, ShadingMode::SssDipole,
                             ShadingMode::SssRandomWalk}) {
        SCOPED_TRACE(shadingModeName(mode));
        const RenderSettings whole = ballSettings(mode);
        const Rendered full = render(s, kBallCamera, whole);
        const int count = 6;
        for (int i = 0; i < count; ++i) {
            RenderSettings rs = whole;
            rs.crop = tileWindow(i, count, rs.width, rs.height);
            rs.threads = 1 + i % 2; // any thread count
            const Rendered tile = render(s, kBallCamera, rs);
            ASSERT_EQ(tile.renderer->film().width(), rs.crop.width());
            for (Aov a : kAllAovs)
                EXPECT_TRUE(sameBits(tile.renderer->film().resolve(a),
                                     cropOf(full.renderer->film().resolve(a), rs.crop)))
                    << "tile " << i << ", " << aovName(a);
        }
    }
}

TEST(Tiles, MergedTilesAreTheWholeRenderBitForBit) {
    const std::string dir = tempDir("tiles-merge");
    const std::vector<std::string> paths = renderTiles(dir, ShadingMode::Hybrid, 4);
    const Rendered full = render(ballScene(), kBallCamera, ballSettings(ShadingMode::Hybrid));
    TileHeader frame;
    std::vector<Image> merged;
    // In any order.
    ASSERT_EQ(mergeTiles({paths[2], paths[0], paths[3], paths[1]}, &frame, &merged), "");
    ASSERT_EQ(merged.size(), kAllAovs.size());
    for (size_t a = 0; a < kAllAovs.size(); ++a)
        EXPECT_TRUE(sameBits(merged[a], full.renderer->film().resolve(kAllAovs[a])))
            << aovName(kAllAovs[a]);
    EXPECT_EQ(frame.imageWidth, 37);
    EXPECT_EQ(frame.samplesPerPixel, 5);
    fs::remove_all(dir);
}

TEST(Tiles, MergeRefusesTilesThatDoNotMakeOneFrame) {
    const std::string dir = tempDir("tiles-refuse");
    const std::vector<std::string> paths = renderTiles(dir, ShadingMode::Wavelength, 4);
    TileHeader frame;
    std::vector<Image> merged;
    auto refusal = [&](const std::vector<std::string>& p) {
        return mergeTiles(p, &frame, &merged);
    };
    // A missing tile is named.
    EXPECT_NE(refusal({paths[0], paths[1], paths[3]}).find("missing tile(s) 2 of 4"),
              std::string::npos)
        << refusal({paths[0], paths[1], paths[3]});
    // The same tile twice.
    EXPECT_NE(refusal({paths[0], paths[1], paths[1], paths[2], paths[3]}).find("given twice"),
              std::string::npos);
    // A tile of another frame (another job key), naming what differs.
    {
        const SceneDesc s = ballScene();
        RenderSettings rs = ballSettings(ShadingMode::Wavelength);
        rs.samplesPerPixel = 3;
        rs.crop = tileWindow(2, 4, rs.width, rs.height);
        const Rendered r = render(s, kBallCamera, rs);
        const std::string other = dir + "/other.exr";
        ASSERT_EQ(writeTile(r.renderer->film(), headerFor(rs, 2, 4, "fedcba9876543210"), other),
                  "");
        const std::string why = refusal({paths[0], paths[1], other, paths[3]});
        EXPECT_NE(why.find("does not belong"), std::string::npos) << why;
        EXPECT_NE(why.find("'spp=5' against 'spp=3'"), std::string::npos) << why;
    }
    // Crop windows that overlap.
    {
        const SceneDesc s = ballScene();
        RenderSettings rs = ballSettings(ShadingMode::Wavelength);
        std::vector<std::string> crops;
        for (const PixelWindow& w : {PixelWindow{0, 0, 20, 29}, PixelWindow{19, 0, 37, 29}}) {
            rs.crop = w;
            const Rendered r = render(s, kBallCamera, rs);
            TileHeader h = headerFor(rs, -1, 0, "0123456789abcdef");
            h.window = w;
            crops.push_back(dir + "/crop-" + std::to_string(w.x0) + ".exr");
            ASSERT_EQ(writeTile(r.renderer->film(), h, crops.back()), "");
        }
        const std::string why = refusal(crops);
        EXPECT_NE(why.find("overlaps"), std::string::npos) << why;
    }
    // Not a tile, and not an image.
    const std::string plain = dir + "/plain.exr", junk = dir + "/junk.exr";
    ASSERT_EQ(writeImageAtomic(plain, Image(37, 29, 3, 0.5f)), "");
    { std::ofstream(junk) << "not an image"; }
    EXPECT_NE(refusal({plain}).find("not a Dermis tile"), std::string::npos) << refusal({plain});
    EXPECT_NE(refusal({paths[0], junk}).find(junk), std::string::npos);
    EXPECT_NE(refusal({}).find("no tiles"), std::string::npos);
    // The four together still merge (none of the refusals touched them).
    EXPECT_EQ(refusal(paths), "");
    fs::remove_all(dir);
}

// Every setting that changes a pixel changes the job key's text.
TEST(Tiles, SettingsDescriptionNamesEverySettingThatChangesPixels) {
    const RenderSettings base = ballSettings(ShadingMode::Hybrid);
    const std::string text = describeSettings(base);
    std::vector<RenderSettings> changed(12, base);
    changed[0].width++;
    changed[1].samplesPerPixel++;
    changed[2].maxDepth++;
    changed[3].seed++;
    changed[4].shading.mode = ShadingMode::Wavelength;
    changed[5].shading.normalMapChoice = NormalMapChoice::Red;
    changed[6].dipole.sampleSpacingMm *= 2;
    changed[7].dipole.indirect = false;
    changed[8].hybrid.nearRadiusMm += 1;
    changed[9].hybrid.cache.irradianceRays++;
    changed[10].dipole.maxSolidAngle *= 2;
    changed[11].hybrid.cache.focusRadiusMm *= 2;
    for (size_t i = 0; i < changed.size(); ++i)
        EXPECT_NE(describeSettings(changed[i]), text) << "setting " << i;
    RenderSettings same = base;
    same.threads = 7;
    same.crop = {0, 0, 5, 5};
    EXPECT_EQ(describeSettings(same), text);
}

// A preview (Renderer::renderPreview) holds a pixel per block of pixels: the block's first
// pixel's first sample, the one the first pass traces there, in every AOV; the film's passes
// are those of a render without it (cropped or not: blocks start at the window's corner).
TEST(Preview, BlocksShowTheirFirstPixelsFirstSampleAndTheFilmIsUnchanged) {
    World world;
    std::string error;
    ASSERT_TRUE(world.build(ballScene(), WorldOptions{}, &error)) << error;
    for (const PixelWindow crop : {PixelWindow{}, PixelWindow{5, 3, 30, 20}}) {
        SCOPED_TRACE(crop.empty() ? "whole image" : "cropped");
        RenderSettings rs = ballSettings(ShadingMode::SssRandomWalk);
        rs.crop = crop;
        const Camera camera(kBallCamera, rs.width, rs.height);
        Renderer withPreview(world, camera, rs), without(world, camera, rs);
        const int block = 4;
        Film preview;
        ASSERT_TRUE(withPreview.renderPreview(block, &preview));
        EXPECT_EQ(withPreview.film().samplesPerPixel(), 0);
        ASSERT_TRUE(withPreview.renderPass(1));
        ASSERT_TRUE(without.renderPass(1));
        for (const Aov aov : kAllAovs) {
            SCOPED_TRACE(aovName(aov));
            const Image shown = preview.resolve(aov), pass = withPreview.film().resolve(aov);
            EXPECT_TRUE(sameBits(pass, without.film().resolve(aov)));
            ASSERT_EQ(preview.block(), block);
            ASSERT_EQ(shown.width, (pass.width + block - 1) / block);
            ASSERT_EQ(shown.height, (pass.height + block - 1) / block);
            EXPECT_EQ(preview.originX(), withPreview.film().originX());
            EXPECT_EQ(preview.originY(), withPreview.film().originY());
            for (int y = 0; y < shown.height; ++y)
                for (int x = 0; x < shown.width; ++x)
                    for (int c = 0; c < shown.channels; ++c)
                        ASSERT_EQ(shown.at(x, y)[c], pass.at(x * block, y * block)[c])
                            << "block " << x << "," << y;
        }
    }
    EXPECT_EQ(previewBlockSize(200, 150), 1);
    EXPECT_EQ(previewBlockSize(400, 300), 2);
    EXPECT_EQ(previewBlockSize(512, 341), 4);
    EXPECT_EQ(previewBlockSize(1920, 1080), 8);
    EXPECT_EQ(previewBlockSize(16384, 16384), 8);
}

namespace {
// A plane 2 wide seen head-on at 40 x 40 pixels, one sample each: 30 degrees across from 4
// units away, it covers about 37 of 40 pixels.
Rendered planeHeadOn(const MeshDesc& plane, bool keepHitLocations = false) {
    SceneDesc s;
    addMesh(s, plane, Mat4(1), addMaterial(s, lambert(RGB(0.5f))));
    s.lights.push_back(uniformDome());
    RenderSettings rs;
    rs.width = rs.height = 40;
    rs.samplesPerPixel = 1;
    rs.keepHitLocations = keepHitLocations;
    return render(s, lookAtCamera(Vec3(0, 0, 4), Vec3(0), 30), rs);
}
} // namespace

// The uv AOV is the texture coordinates at the first hit: across a plane with u = x and v = y
// seen head-on, it runs from 0 to 1; off the plane it is 0.
TEST(Aovs, UvIsTheFirstHitsTextureCoordinates) {
    const Rendered r = planeHeadOn(makePlane(2));
    const Image uv = r.renderer->film().resolve(Aov::Uv);
    ASSERT_EQ(uv.channels, 2);
    EXPECT_NEAR(uv.at(20, 20)[0], 0.5f, 0.03f);
    EXPECT_NEAR(uv.at(20, 20)[1], 0.5f, 0.03f);
    EXPECT_LT(uv.at(10, 20)[0], 0.3f) << "u grows to the right";
    EXPECT_GT(uv.at(30, 20)[0], 0.7f);
    EXPECT_GT(uv.at(20, 10)[1], 0.7f) << "v grows upwards (image rows run down)";
    EXPECT_EQ(uv.at(0, 0)[0], 0.0f) << "a miss has no uv";
}

// A primvar AOV is the primvar at each pixel's first hit: a primvar that holds the plane's
// texture coordinates per vertex equals the uv AOV there; a miss, and a primvar the mesh lacks,
// are 0. A film that keeps no hit locations (the default: they cost every render 16 bytes a
// pixel) has none to give, and the AOV is 0.
TEST(Aovs, PrimvarAovIsThePrimvarAtTheFirstHit) {
    MeshDesc plane = makePlane(2, 3);
    MeshPrimvar uvs{4, {}, false};
    for (const Vec2& uv : plane.uvs)
        uvs.values.emplace_back(uv, 1, 0);
    plane.primvars = {uvs};
    {
        const Rendered r = planeHeadOn(plane);
        EXPECT_EQ(r.renderer->film().hitLocations(), nullptr);
        const Image pv = primvarAov(*r.world, r.renderer->film(), 4);
        EXPECT_EQ(*std::max_element(pv.pixels.begin(), pv.pixels.end()), 0.0f);
    }
    const Rendered r = planeHeadOn(plane, true);
    const Image uv = r.renderer->film().resolve(Aov::Uv);
    const Image pv = primvarAov(*r.world, r.renderer->film(), 4);
    ASSERT_EQ(pv.channels, 4);
    ASSERT_EQ(pv.width, 40);
    int hits = 0;
    for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 40; ++x) {
            const bool hit = pv.at(x, y)[2] > 0.5f; // 1, interpolated
            hits += hit;
            for (int c = 0; c < 2; ++c)
                ASSERT_NEAR(pv.at(x, y)[c], uv.at(x, y)[c], 1e-6f) << x << ", " << y;
            if (!hit) {
                EXPECT_EQ(pv.at(x, y)[0], 0.0f) << "a miss is 0";
            }
        }
    EXPECT_GT(hits, 1000);
    EXPECT_LT(hits, 1600) << "the plane does not fill the frame";
    const Image none = primvarAov(*r.world, r.renderer->film(), 5);
    EXPECT_EQ(*std::max_element(none.pixels.begin(), none.pixels.end()), 0.0f);
}
