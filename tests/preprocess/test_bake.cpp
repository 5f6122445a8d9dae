// Texture-space baking: normals, positions, curvature and charts of meshes with known answers.
#include "preprocess/bake.h"
#include "preprocess/jobs.h"
#include "preprocess_test_util.h"
#include "render/primitives.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

using namespace dermis;
using namespace dermis::test;

namespace {

TriMesh sphere(float radius) {
    return buildTriMesh(makeSphere(radius, 96, 48));
}

} // namespace

TEST(Bake, SphereNormalsPositionsAndCurvature) {
    const float r = 2.0f;
    BakeParams p;
    p.width = p.height = 256;
    BakeResult out;
    std::vector<std::string> errors;
    ASSERT_TRUE(bakeMesh(sphere(r), p, out, errors)) << (errors.empty() ? "" : errors[0]);
    EXPECT_GT(out.coverage, 0.9);
    EXPECT_LT(out.overlapFraction, 0.01);
    EXPECT_EQ(out.chartCount, 1); // the seam is a cut in uv, not a separate chart
    double maxAngle = 0, sumCurv = 0;
    int n = 0;
    for (int y = 0; y < p.height; ++y)
        for (int x = 0; x < p.width; ++x) {
            if (out.charts.at(x, y) < 0) continue;
            const Vec3 pos = out.position.rgb(x, y), nrm = out.normal.rgb(x, y);
            ASSERT_NEAR(glm::length(pos), r, 0.01f * r) << x << "," << y;
            maxAngle = std::max(maxAngle, angleDeg(nrm, glm::normalize(pos)));
            sumCurv += out.curvature.at(x, y)[0];
            ++n;
        }
    EXPECT_LT(maxAngle, 1.0);
    EXPECT_NEAR(sumCurv / n, 1.0 / r, 0.03 / r); // mean curvature of a sphere: 1 / r
    // Texel size: the equator's circumference spread over the map's width.
    EXPECT_NEAR(out.texelWorldSize, 2 * kPi * r / p.width, 0.5 * 2 * kPi * r / p.width);
}

// Projection from a finer mesh: a flat plane takes the normals of a rippled one above and
// below it (z = a sin(2 pi x / L)), traced with Embree.
TEST(Bake, ProjectionFromASourceMeshTakesItsNormals) {
    const float a = 0.05f, wavelength = 0.5f;
    auto height = [&](float x) { return a * std::sin(2 * kPi * x / wavelength); };
    auto slope = [&](float x) {
        return a * 2 * kPi / wavelength * std::cos(2 * kPi * x / wavelength);
    };
    MeshDesc rippled = makePlane(2, 200);
    rippled.normals.clear();
    for (Vec3& p : rippled.positions) {
        p.z = height(p.x);
        rippled.normals.push_back(glm::normalize(Vec3(-slope(p.x), 0, 1)));
    }
    BakeParams params;
    params.width = params.height = 64;
    BakeResult out;
    std::vector<std::string> errors;
    ASSERT_TRUE(bakeMesh(buildTriMesh(makePlane(2, 1)), params, out, errors));
    ASSERT_TRUE(projectFromSource(buildTriMesh(rippled), 0.2f, out, errors))
        << (errors.empty() ? "" : errors[0]);
    EXPECT_GT(out.projectedFraction, 0.99);
    double sum = 0, worstZ = 0;
    int n = 0;
    for (int y = 0; y < params.height; ++y)
        for (int x = 0; x < params.width; ++x) {
            if (out.charts.at(x, y) < 0) continue;
            const Vec3 p = out.position.rgb(x, y);
            worstZ = std::max(worstZ, double(std::abs(p.z - height(p.x))));
            sum += angleDeg(out.normal.rgb(x, y), glm::normalize(Vec3(-slope(p.x), 0, 1)));
            ++n;
        }
    std::printf("projected: mean normal error %.3f deg, worst height error %.5f\n", sum / n,
                worstZ);
    EXPECT_LT(sum / n, 0.5);
    EXPECT_LT(worstZ, 0.002);
    // Beyond the cage's depth nothing is found, and the bake keeps its own normals.
    BakeResult far;
    ASSERT_TRUE(bakeMesh(buildTriMesh(makePlane(2, 1)), params, far, errors));
    ASSERT_TRUE(projectFromSource(buildTriMesh(rippled), 0.01f, far, errors));
    EXPECT_LT(far.projectedFraction, 0.6);
    EXPECT_FALSE(projectFromSource(TriMesh(), 0.1f, far, errors));
}

TEST(Bake, PaddingFillsAroundChartsWithoutClaimingThem) {
    TriMesh m;
    m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
    m.indices = {0, 1, 2};
    m.normals = {Vec3(0, 0, 1), Vec3(0, 0, 1), Vec3(0, 0, 1)};
    m.uvs = {Vec2(0.25f, 0.25f), Vec2(0.75f, 0.25f), Vec2(0.25f, 0.75f)};
    BakeParams p;
    p.width = p.height = 32;
    p.padding = 2;
    BakeResult out;
    std::vector<std::string> errors;
    ASSERT_TRUE(bakeMesh(m, p, out, errors));
    // Texel (6, 10) is left of the chart (which starts at u = 0.25, x = 8): padded, not charted.
    EXPECT_EQ(out.charts.at(6, 10), -1);
    EXPECT_NEAR(glm::length(out.position.rgb(6, 10)), glm::length(out.position.rgb(8, 10)), 0.1f);
    EXPECT_GT(glm::length(out.position.rgb(6, 10)), 0.0f);
    // Far away, nothing.
    EXPECT_EQ(out.position.rgb(1, 30), Vec3(0));
    EXPECT_EQ(out.normal.rgb(1, 30), Vec3(0, 0, 1));
}

TEST(Bake, OverlapsAndChartsAreCounted) {
    // Two separate squares mapped to the same uvs: two charts, fully overlapping.
    MeshDesc a = makePlane(1), b = makePlane(1);
    for (Vec3& q : b.positions)
        q += Vec3(5, 0, 0);
    TriMesh ta = buildTriMesh(a), tb = buildTriMesh(b);
    const uint32_t base = uint32_t(ta.positions.size());
    ta.positions.insert(ta.positions.end(), tb.positions.begin(), tb.positions.end());
    for (uint32_t i : tb.indices)
        ta.indices.push_back(base + i);
    ta.normals.insert(ta.normals.end(), tb.normals.begin(), tb.normals.end());
    ta.uvs.insert(ta.uvs.end(), tb.uvs.begin(), tb.uvs.end());
    ta.tangents.insert(ta.tangents.end(), tb.tangents.begin(), tb.tangents.end());
    BakeParams p;
    p.width = p.height = 64;
    BakeResult out;
    std::vector<std::string> errors;
    ASSERT_TRUE(bakeMesh(ta, p, out, errors));
    EXPECT_EQ(out.chartCount, 2);
    EXPECT_GT(out.overlapFraction, 0.9);
}

TEST(Bake, BadInputIsRefused) {
    std::vector<std::string> errors;
    BakeResult out;
    TriMesh noUv = sphere(1);
    noUv.uvs.clear();
    EXPECT_FALSE(bakeMesh(noUv, BakeParams(), out, errors));
    ASSERT_FALSE(errors.empty());
    EXPECT_NE(errors[0].find("texture coordinates"), std::string::npos);
    errors.clear();
    BakeParams huge;
    huge.width = 0;
    EXPECT_FALSE(bakeMesh(sphere(1), huge, out, errors));
    EXPECT_NE(errors.at(0).find("not usable"), std::string::npos);
    // Every triangle degenerate in uv.
    TriMesh flat = sphere(1);
    for (Vec2& uv : flat.uvs)
        uv = Vec2(0.5f);
    errors.clear();
    EXPECT_FALSE(bakeMesh(flat, BakeParams(), out, errors));
}

TEST(BakeJob, MissingMeshWritesNothing) {
    TempDir tmp;
    BakeJob job;
    job.mesh = (tmp / "absent.gltf");
    job.outputDir = tmp / "out";
    const JobOutcome r = runBakeJob(job);
    EXPECT_FALSE(r.ok);
    ASSERT_FALSE(r.errors.empty());
    EXPECT_NE(r.errors[0].find("absent.gltf"), std::string::npos);
    EXPECT_EQ(countFiles(tmp / "out"), 0);
}
