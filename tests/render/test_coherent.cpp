// Coherent rays through Embree's packets against the same rays one by one, on the shipped head
// (Lee Perry-Smith, CC BY 3.0): the renderer traces every pixel's camera rays, and their first
// hits' shadow rays, as packets, so a packet must find exactly what single rays find.
#include "render/framing.h"
#include "render/gltf_loader.h"
#include "render/renderer.h"
#include "render/world.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <random>

using namespace dermis;

namespace {
const std::string kHead =
    std::string(DERMIS_SOURCE_DIR) + "/data/lee-perry-smith/LeePerrySmith.glb";

void expectSameHits(const World& w, const std::vector<Ray>& rays) {
    std::vector<SurfaceHit> packed(rays.size());
    std::unique_ptr<bool[]> found(new bool[rays.size()]);
    w.intersectCoherent(rays.data(), int(rays.size()), packed.data(), found.get());
    size_t hits = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        SurfaceHit single;
        const bool one = w.intersect(rays[i], &single);
        ASSERT_EQ(found[i], one) << "ray " << i;
        if (!one) continue;
        ++hits;
        EXPECT_EQ(packed[i].instance, single.instance) << "ray " << i;
        EXPECT_EQ(packed[i].triangle, single.triangle) << "ray " << i;
        EXPECT_EQ(packed[i].t, single.t) << "ray " << i;
        EXPECT_EQ(packed[i].p, single.p) << "ray " << i;
        EXPECT_EQ(packed[i].ns, single.ns) << "ray " << i;
    }
    EXPECT_GT(hits, rays.size() / 4) << "the rays should mostly hit the head";
}

// Shadow rays from the rays' hits (towards a light low on one side, so that the head shadows
// itself; every fifth stopping short, as towards an area light) in packets and one at a time.
void expectSameOcclusion(const World& w, const std::vector<Ray>& rays) {
    const Vec3 toLight = glm::normalize(Vec3(0.9f, 0.2f, -0.3f));
    std::vector<Ray> shadows;
    for (const Ray& r : rays) {
        SurfaceHit h;
        if (!w.intersect(r, &h)) continue;
        Ray s;
        s.o = offsetRayOrigin(h.p, h.pError, h.ng, toLight);
        s.d = toLight;
        if (shadows.size() % 5 == 0) s.tMax = 0.02f;
        shadows.push_back(s);
    }
    shadows[7].d = Vec3(0); // never reaches Embree: not occluded, as occluded() says
    std::unique_ptr<bool[]> packed(new bool[shadows.size()]);
    w.occludedCoherent(shadows.data(), int(shadows.size()), packed.get());
    size_t dark = 0;
    for (size_t i = 0; i < shadows.size(); ++i) {
        ASSERT_EQ(packed[i], w.occluded(shadows[i])) << "shadow ray " << i;
        dark += packed[i];
    }
    EXPECT_GT(dark, shadows.size() / 20) << "some shadow rays should be occluded";
    EXPECT_LT(dark, shadows.size() - shadows.size() / 20) << "and some not";
}
} // namespace

TEST(CoherentRays, PacketsFindTheHitsOfSingleRaysOnTheHead) {
    if (!std::filesystem::exists(kHead)) GTEST_SKIP() << "the head is absent (" << kHead << ")";
    SceneDesc scene;
    ASSERT_EQ(loadGltf(kHead, GltfLoadOptions(), &scene), "");
    World w;
    std::string err;
    ASSERT_TRUE(w.build(scene, WorldOptions(), &err)) << err;
    CameraDesc cd = frameBounds(w.boundsMin(), w.boundsMax(), 30, 1);
    cd.verticalFovDegrees = 16;
    const int n = 96;
    const Camera cam(cd, n, n);
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0, 1);
    // A pixel's 16 jittered samples per packet pair, as the renderer traces them; a count that
    // leaves a partial packet; and rays that must not reach Embree (NaN, zero direction).
    std::vector<Ray> rays;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
            for (int s = 0; s < 16; ++s)
                rays.push_back(cam.generateRay(x + u(rng), y + u(rng), Vec2(u(rng), u(rng))));
    rays.resize(rays.size() - 5);
    Ray bad = rays[100];
    bad.d = Vec3(std::numeric_limits<float>::quiet_NaN(), 0, 1);
    rays[101] = bad;
    bad.d = Vec3(0);
    rays[102] = bad;
    expectSameHits(w, rays);
    expectSameOcclusion(w, rays);
}

// The renderer with packets is the renderer with single rays: the same image to the bit as a
// render whose passes trace one camera ray at a time (pixel by pixel, debugSample).
TEST(CoherentRays, RendererImageIsTheSingleRayImage) {
    if (!std::filesystem::exists(kHead)) GTEST_SKIP() << "the head is absent (" << kHead << ")";
    SceneDesc scene;
    ASSERT_EQ(loadGltf(kHead, GltfLoadOptions(), &scene), "");
    LightDesc sun; // distant, shining down -z
    sun.intensity = 3;
    scene.lights.push_back(sun);
    World w;
    std::string err;
    ASSERT_TRUE(w.build(scene, WorldOptions(), &err)) << err;
    CameraDesc cd = frameBounds(w.boundsMin(), w.boundsMax(), 30, 1);
    RenderSettings rs;
    rs.width = rs.height = 24;
    rs.samplesPerPixel = 4;
    rs.threads = 1;
    Renderer r(w, Camera(cd, rs.width, rs.height), rs);
    ASSERT_TRUE(r.renderPass(4)); // one pass: each pixel's four rays are one packet
    const RGB* img = r.film().colorSum();
    for (int y = 0; y < rs.height; ++y)
        for (int x = 0; x < rs.width; ++x) {
            RGB single(0); // summed in the pass's order
            for (int sample = 0; sample < 4; ++sample)
                single += r.debugSample(x, y, sample, nullptr);
            EXPECT_EQ(img[y * rs.width + x], single) << x << "," << y;
        }
}
