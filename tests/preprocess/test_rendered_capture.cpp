// Photometric stereo on images the engine renders under the four spherical gradient patterns
// (dome lights with lat-long images of P_c = 1 and P_i = (1 + w_i) / 2), with known normals.
#include "common/bump_maps.h"
#include "common/render_helpers.h"
#include "preprocess/photometric.h"
#include "preprocess_test_util.h"
#include "render/lights.h"

#include <gtest/gtest.h>

using namespace dermis;
using namespace dermis::test;

namespace {

std::string writeGradientDome(const std::string& dir, int pattern) {
    const int w = 256, h = 128;
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Vec3 d = latLongToDir(Vec2((x + 0.5f) / w, (y + 0.5f) / h));
            const float v = pattern == kPatternC ? 1.0f : 0.5f * (1 + d[pattern - 1]);
            img.setRgb(x, y, RGB(v));
        }
    const std::string path = dir + "/gradient" + std::to_string(pattern) + ".exr";
    EXPECT_EQ(writeImageAtomic(path, img), "");
    return path;
}

struct Capture {
    ImageSet set;
    Image trueNormal; // the normal AOV (interpolated geometric normals)
    Image primId;
};

// The scene under each pattern, seen by `cam`; diffuse only (a cross-polarised capture).
Capture renderCaptureOf(SceneDesc scene, const CameraDesc& cam, RenderSettings rs,
                        const std::string& dir) {
    Capture c;
    for (int p = 0; p < kPatternCount; ++p) {
        SceneDesc s = scene;
        LightDesc dome;
        dome.type = LightType::Dome;
        dome.texture.path = writeGradientDome(dir, p);
        dome.texture.colorSpace = "raw";
        dome.visibleToCamera = false;
        s.lights.push_back(dome);
        const Rendered r = render(s, cam, rs);
        c.set.cross[p] = r.color();
        c.set.crossNames[p] = "render " + std::to_string(p);
        if (p == 0) {
            c.trueNormal = r.renderer->film().resolve(Aov::Normal);
            c.primId = r.renderer->film().resolve(Aov::PrimId);
        }
    }
    return c;
}

PhotometricResult solve(const Capture& c) {
    PhotometricResult res;
    std::vector<std::string> errors;
    EXPECT_TRUE(computePhotometricNormals(c.set, PhotometricParams(), res, errors))
        << (errors.empty() ? "" : errors[0]);
    return res;
}

// Pixels whose 3x3 neighbourhood is all geometry (no silhouette pixels).
bool interior(const Image& primId, int x, int y) {
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
            const int xx = x + dx, yy = y + dy;
            if (xx < 0 || yy < 0 || xx >= primId.width || yy >= primId.height) return false;
            if (primId.at(xx, yy)[0] < 0) return false;
        }
    return true;
}

} // namespace

TEST(RenderedCapture, LambertianSphereNormalsWithinOneDegree) {
    TempDir tmp;
    SceneDesc s;
    addMesh(s, makeSphere(1, 128, 64), Mat4(1), addMaterial(s, lambert(RGB(0.6f))), 1);
    RenderSettings rs;
    rs.width = rs.height = 28;
    rs.samplesPerPixel = 4096; // the error is noise: 2.5 deg at 256 spp, 1.3 at 1024
    rs.maxDepth = 1;
    const Capture c =
        renderCaptureOf(s, lookAtCamera(Vec3(0, 0, 60), Vec3(0), 2.1f), rs, tmp.path());
    const PhotometricResult res = solve(c);
    for (int k = 0; k < 3; ++k) {
        double sum = 0;
        int n = 0;
        for (int y = 0; y < rs.height; ++y)
            for (int x = 0; x < rs.width; ++x) {
                if (!interior(c.primId, x, y)) continue;
                const Vec3 truth = glm::normalize(c.trueNormal.rgb(x, y));
                if (truth.z < 0.3f) continue; // grazing: a pixel spans many normals
                sum += angleDeg(res.diffuseNormal[k].rgb(x, y), truth);
                ++n;
            }
        ASSERT_GT(n, 250);
        std::printf("channel %d: mean angular error %.3f deg over %d pixels\n", k, sum / n, n);
        EXPECT_LT(sum / n, 1.0) << "channel " << k;
    }
}

TEST(RenderedCapture, LambertianBumpyPlaneRecoversItsNormalMap) {
    TempDir tmp;
    const BumpMapPaths maps = writeBumpMaps(tmp.path(), 96);
    SceneDesc s;
    MaterialDesc m = lambert(RGB(0.6f));
    const int tex = addNormalTexture(s, maps.specular);
    for (NormalInput& n : m.diffuseNormal)
        n.texture = tex;
    addMesh(s, makePlane(2), Mat4(1), addMaterial(s, m), 1);
    RenderSettings rs;
    rs.width = rs.height = 48; // half the map's texels across the plane
    rs.samplesPerPixel = 2048;
    rs.maxDepth = 1;
    const Capture c =
        renderCaptureOf(s, lookAtCamera(Vec3(0, 0, 60), Vec3(0), 1.6f), rs, tmp.path());
    const PhotometricResult res = solve(c);
    // The truth: the map, looked up where each pixel centre lands (the plane spans uv [0,1]).
    Image map;
    ASSERT_TRUE(readImage(maps.specular, map).ok);
    double sum = 0;
    int n = 0;
    for (int y = 0; y < rs.height; ++y)
        for (int x = 0; x < rs.width; ++x) {
            if (!interior(c.primId, x, y)) continue;
            // The texels under the pixel (its footprint on the plane), averaged.
            const float half = 60 * std::tan(0.8f * kPi / 180);
            auto uvAt = [&](float px, float py) {
                return Vec2(0.5f + (px / rs.width * 2 - 1) * half / 2,
                            0.5f + (py / rs.height * 2 - 1) * half / 2);
            };
            const Vec2 a = uvAt(float(x), float(y)), b = uvAt(x + 1.0f, y + 1.0f);
            if (a.x < 0.02f || a.y < 0.02f || b.x > 0.98f || b.y > 0.98f) continue;
            Vec3 acc(0);
            for (int ty = int(a.y * map.height); ty < int(std::ceil(b.y * map.height)); ++ty)
                for (int tx = int(a.x * map.width); tx < int(std::ceil(b.x * map.width)); ++tx)
                    acc += map.rgb(tx, ty);
            const Vec3 truth = glm::normalize(acc);
            sum += angleDeg(res.diffuseNormal[1].rgb(x, y), truth);
            ++n;
        }
    ASSERT_GT(n, 1000);
    std::printf("bumpy plane: mean angular error %.3f deg over %d pixels\n", sum / n, n);
    EXPECT_LT(sum / n, 1.5);
}
