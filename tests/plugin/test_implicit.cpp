// Implicit surfaces through both Hydra paths: UsdImaging's scene delegate hands them over as
// coarse meshes (10 segments around), the scene-index path as their own prims. Either way the
// silhouettes must be the analytic outlines (scenes/implicit_shapes.usda, seen from above by an
// orthographic camera).
#include "plugin_test.h"

#include <algorithm>
#include <cmath>
#include <vector>

using namespace dermis;
using namespace dermis::test;

namespace {

// Signed distance (negative inside) to a convex polygon, counter-clockwise.
float polygonDistance(Vec2 p, const std::vector<Vec2>& poly) {
    float outside = -kInfinity, edge = kInfinity;
    for (size_t i = 0; i < poly.size(); ++i) {
        const Vec2 a = poly[i], b = poly[(i + 1) % poly.size()], ab = b - a;
        const Vec2 n = glm::normalize(Vec2(ab.y, -ab.x));
        outside = std::max(outside, glm::dot(p - a, n));
        const float t = std::clamp(glm::dot(p - a, ab) / glm::dot(ab, ab), 0.0f, 1.0f);
        edge = std::min(edge, glm::length(p - (a + t * ab)));
    }
    return outside > 0 ? edge : outside;
}

// The outlines of scenes/implicit_shapes.usda seen from +z (world units): the nearest signed
// distance to any of them.
float outlineDistance(Vec2 p) {
    const float ball = glm::length(p - Vec2(-2, 2)) - 1;
    const float log =
        polygonDistance(p, {{0.25f, 1.4f}, {2.75f, 1.4f}, {2.75f, 2.6f}, {0.25f, 2.6f}});
    // The capsule: points within its radius of its spine, x = -2 and y in [-2.3, -1.3].
    const float pill = glm::length(p - Vec2(-2, std::clamp(p.y, -2.3f, -1.3f))) - 0.5f;
    // The cone: its base (radius 0.8) at x = 0.5, its apex at x = 2.5.
    const float spike = polygonDistance(p, {{0.5f, -2.3f}, {2.5f, -1.5f}, {0.5f, -0.7f}});
    return std::min({ball, log, pill, spike});
}

} // namespace

TEST(ImplicitSurfaces, SilhouettesAreTheAnalyticOutlinesThroughBothHydraPaths) {
    const int size = 400; // 50 pixels per unit: the sphere's radius is 50 pixels
    const float pixel = 8.0f / size;
    for (const bool sceneIndex : {false, true}) {
        SCOPED_TRACE(sceneIndex ? "scene-index path" : "scene-delegate path");
        const std::string out = outPath(sceneIndex ? "sceneindex.exr" : "delegate.exr");
        const RunResult r = hdrender(scene("implicit_shapes.usda") + " -o " + out +
                                     " --aov primId --camera /World/Top --width 400 --height 400" +
                                     " --spp 1 --seed 1" + (sceneIndex ? " --scene-index" : ""));
        ASSERT_EQ(r.exitCode, 0) << r.output;
        const Image prim = readExr(out);
        ASSERT_EQ(prim.width, size);
        int inside = 0, wrong = 0;
        float worst = 0;
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                // Image rows run downwards; the camera looks down -z with +y up.
                const Vec2 p((x + 0.5f) * pixel - 4, 4 - (y + 0.5f) * pixel);
                const float d = outlineDistance(p) / pixel;
                if (std::abs(d) < 1) continue; // a pixel the outline crosses (and its jitter)
                const bool covered = std::lround(prim.at(x, y)[0]) >= 0;
                inside += d < 0;
                if (covered != (d < 0)) {
                    ++wrong;
                    worst = std::max(worst, std::abs(d));
                }
            }
        EXPECT_GT(inside, 20000) << "the shapes are missing";
        EXPECT_EQ(wrong, 0) << wrong << " pixels more than a pixel from the analytic outlines are "
                            << "wrong, up to " << worst << " pixels from them";
    }
}
