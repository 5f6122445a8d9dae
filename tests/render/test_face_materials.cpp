// Per-face materials (MeshDesc::faceMaterials, from GeomSubsets): hits, instances, refinement,
// bad indices, and the irradiance cache, which samples only the faces of a skin material.
#include "common/log_capture.h"
#include "common/render_helpers.h"
#include "render/dipole_cache.h"

using namespace dermis;
using namespace dermis::test;

namespace {

// The material and face of the hit straight down onto (x, y) of the z = 0 plane.
std::pair<int, int> hitAt(const World& world, float x, float y) {
    Ray r;
    r.o = Vec3(x, y, 1);
    r.d = Vec3(0, 0, -1);
    SurfaceHit hit;
    if (!world.intersect(r, &hit)) return {-2, -2};
    return {hit.material, int(hit.face)};
}

// Face centres of makePlane(2, 2): face j * 2 + i spans x in [i - 1, i], y in [j - 1, j].
const Vec2 kCentres[4] = {{-0.5f, -0.5f}, {0.5f, -0.5f}, {-0.5f, 0.5f}, {0.5f, 0.5f}};

SceneDesc fourMaterials() {
    SceneDesc s;
    for (float grey : {0.1f, 0.3f, 0.5f, 0.7f})
        addMaterial(s, lambert(RGB(grey)));
    return s;
}

} // namespace

TEST(FaceMaterials, HitsHaveTheirFacesMaterialOnEveryInstanceAndAfterRefinement) {
    for (const SubdivScheme scheme : {SubdivScheme::None, SubdivScheme::CatmullClark}) {
        SCOPED_TRACE(int(scheme));
        SceneDesc s = fourMaterials();
        MeshDesc plane = makePlane(2, 2);
        plane.scheme = scheme;
        plane.refineLevel = scheme == SubdivScheme::None ? 0 : 2;
        plane.faceMaterials = {-1, 2, -1, 1};
        addMesh(s, plane, Mat4(1), 0);
        // A second placement overrides the material of the faces without their own.
        InstanceDesc moved = s.instances[0];
        moved.transform = glm::translate(Mat4(1), Vec3(5, 0, 0));
        moved.material = 3;
        s.instances.push_back(moved);
        World world;
        std::string err;
        ASSERT_TRUE(world.build(s, WorldOptions(), &err)) << err;
        const int expected[2][4] = {{0, 2, 0, 1}, {3, 2, 3, 1}};
        for (int inst = 0; inst < 2; ++inst)
            for (int f = 0; f < 4; ++f) {
                const auto [material, face] =
                    hitAt(world, kCentres[f].x + 5.0f * float(inst), kCentres[f].y);
                EXPECT_EQ(face, f) << "the face is the authored one";
                EXPECT_EQ(material, expected[inst][f]) << "instance " << inst << ", face " << f;
            }
        ASSERT_EQ(world.instanceCount(), 2);
        EXPECT_EQ(world.instanceMaterials(0), (std::vector<int>{0, 1, 2}));
        EXPECT_EQ(world.instanceMaterials(1), (std::vector<int>{3, 1, 2}));
        for (uint32_t t = 0; t < world.triangleCount(0); ++t) {
            SurfaceHit centre;
            world.surfacePoint(0, t, 1.0f / 3, 1.0f / 3, &centre);
            EXPECT_EQ(world.triangleMaterial(0, t), centre.material);
        }
    }
}

TEST(FaceMaterials, BadIndicesAndCountsWarnAndKeepTheMeshsMaterial) {
    SceneDesc s = fourMaterials();
    MeshDesc plane = makePlane(2, 2);
    plane.name = "/Head/Mesh";
    plane.faceMaterials = {7, -5, 1}; // out of range twice, one face short
    addMesh(s, plane, Mat4(1), 0);
    LogCapture log;
    World world;
    std::string err;
    ASSERT_TRUE(world.build(s, WorldOptions(), &err)) << err;
    EXPECT_TRUE(log.contains("mesh '/Head/Mesh': 3 face materials for 4 faces"));
    EXPECT_TRUE(log.contains("mesh '/Head/Mesh': 2 face material(s) out of range"));
    const int expected[4] = {0, 0, 1, 0};
    for (int f = 0; f < 4; ++f)
        EXPECT_EQ(hitAt(world, kCentres[f].x, kCentres[f].y).first, expected[f]) << f;
}

TEST(FaceMaterials, IrradianceCacheSamplesOnlyTheSkinFaces) {
    SceneDesc s;
    const int preview = addMaterial(s, MaterialDesc::fallback());
    MaterialDesc skin = MaterialDesc::defaultSkin();
    skin.scattering.unitsPerMm = 0.1f; // a sample each 0.1 units at 1 mm
    const int skinIndex = addMaterial(s, skin);
    MeshDesc plane = makePlane(2, 2);
    plane.faceMaterials = {-1, skinIndex, -1, skinIndex}; // the x > 0 half
    addMesh(s, plane, Mat4(1), preview);
    addMesh(s, makePlane(2, 2), glm::translate(Mat4(1), Vec3(5, 0, 0)), preview);
    World world;
    std::string err;
    ASSERT_TRUE(world.build(s, WorldOptions(), &err)) << err;
    DipoleSettings settings;
    settings.sampleSpacingMm = 1;
    const IrradianceFn fn = [](const SurfaceHit&, Rng&, PathCounters&) {
        return LayerIrradiance{RGB(1), RGB(0.5f)};
    };
    const DipoleCache cache(world, settings, fn, 3, [&](int material) {
        return world.material(material).type == MaterialType::Skin;
    });
    ASSERT_TRUE(cache.covers(0));
    EXPECT_FALSE(cache.covers(1)) << "an instance without skin faces has no samples";
    EXPECT_EQ(cache.scaleMaterial(0), skinIndex);
    const std::vector<IrradianceSample>& samples = cache.tree(0)->samples();
    for (const IrradianceSample& p : samples)
        ASSERT_GE(p.p.x, -1e-5f) << "a sample on a face of the preview material";
    // Half of the 2 x 2 plane at 0.1 units a sample: about 200 samples.
    EXPECT_NEAR(double(samples.size()), 200.0, 4.0);
}
