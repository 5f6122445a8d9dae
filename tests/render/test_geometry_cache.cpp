// GeometryCache: what a World build reuses, refits and builds, and that the result traces like
// a World built from nothing.
#include "render/geometry_cache.h"
#include "render/primitives.h"
#include "render/world.h"

#include <glm/gtc/matrix_transform.hpp>

#include <memory>
#include <set>

#include <gtest/gtest.h>

using namespace dermis;

namespace {

SceneDesc twoMeshes(const Mat4& sphereXf, float planeLift, uint64_t planeVersion) {
    SceneDesc s;
    MeshDesc sphere = makeSphere(0.5f, 24, 12);
    sphere.cacheSlot = 1;
    sphere.cacheVersion = 1;
    MeshDesc plane = makePlane(4, 4);
    for (Vec3& p : plane.positions)
        p.z += planeLift;
    plane.cacheSlot = 2;
    plane.cacheVersion = planeVersion;
    s.meshes = {sphere, plane};
    InstanceDesc a, b;
    a.mesh = 0;
    a.transform = sphereXf;
    b.mesh = 1;
    s.instances = {a, b};
    return s;
}

// Distance along a ray down the z axis onto the scene (the plane's normal) at x, y.
float depthAt(const World& w, float x, float y) {
    Ray r;
    r.o = Vec3(x, y, 10);
    r.d = Vec3(0, 0, -1);
    SurfaceHit hit;
    return w.intersect(r, &hit) ? hit.t : -1;
}

void expectSameDepths(const World& a, const World& b) {
    for (float x = -1.5f; x <= 1.5f; x += 0.25f)
        for (float y = -1.5f; y <= 1.5f; y += 0.25f)
            EXPECT_FLOAT_EQ(depthAt(a, x, y), depthAt(b, x, y)) << "at " << x << ", " << y;
}

GeometryCounts build(World& w, const SceneDesc& s, GeometryCache* cache) {
    WorldOptions o;
    o.cache = cache;
    std::string err;
    EXPECT_TRUE(w.build(s, o, &err)) << err;
    return w.stats().geometry;
}

} // namespace

TEST(GeometryCache, ReusesOnTransformEditsRefitsOnPointEditsRebuildsOnTopology) {
    GeometryCache cache;
    const Mat4 here(1), there = glm::translate(Mat4(1), Vec3(0.7f, 0.2f, -0.3f));
    {
        World w;
        const GeometryCounts c = build(w, twoMeshes(here, 0, 1), &cache);
        EXPECT_EQ(c.built, 2);
        EXPECT_EQ(c.reused + c.refit, 0);
    }
    {
        // The sphere moves: both BVHs are reused, and it traces like a new World.
        World w, fresh;
        const GeometryCounts c = build(w, twoMeshes(there, 0, 1), &cache);
        EXPECT_EQ(c.reused, 2);
        EXPECT_EQ(c.built + c.refit, 0);
        build(fresh, twoMeshes(there, 0, 1), nullptr);
        expectSameDepths(w, fresh);
        EXPECT_NEAR(depthAt(w, 0.7f, 0.2f), 10 + 0.3f - 0.5f, 1e-3f);
    }
    {
        // The plane's points move (a new version, the same triangles): refitted.
        World w, fresh;
        const GeometryCounts c = build(w, twoMeshes(there, -0.25f, 2), &cache);
        EXPECT_EQ(c.refit, 1);
        EXPECT_EQ(c.reused, 1);
        EXPECT_EQ(c.built, 0);
        build(fresh, twoMeshes(there, -0.25f, 2), nullptr);
        expectSameDepths(w, fresh);
        EXPECT_NEAR(depthAt(w, -1.5f, 1.5f), 10.25f, 1e-4f);
    }
    {
        // New topology for the plane: built again.
        SceneDesc s = twoMeshes(there, -0.25f, 3);
        s.meshes[1] = makePlane(4, 2);
        s.meshes[1].cacheSlot = 2;
        s.meshes[1].cacheVersion = 3;
        World w;
        const GeometryCounts c = build(w, s, &cache);
        EXPECT_EQ(c.built, 1);
        EXPECT_EQ(c.reused, 1);
        EXPECT_NEAR(depthAt(w, -1.5f, 1.5f), 10.0f, 1e-4f);
    }
    {
        // The plane is gone (hidden or removed): its slot is dropped.
        SceneDesc s = twoMeshes(there, 0, 1);
        s.meshes.pop_back();
        s.instances.pop_back();
        World w;
        build(w, s, &cache);
        EXPECT_EQ(cache.size(), 1u);
        EXPECT_FLOAT_EQ(depthAt(w, -1.5f, 1.5f), -1);
    }
}

TEST(GeometryCache, DoesNotRefitAMeshThatAWorldStillReads) {
    GeometryCache cache;
    World first;
    build(first, twoMeshes(Mat4(1), 0, 1), &cache);
    // `first` still reads the plane's arrays: the new version must be built beside them.
    World second;
    const GeometryCounts c = build(second, twoMeshes(Mat4(1), -0.25f, 2), &cache);
    EXPECT_EQ(c.built, 1);
    EXPECT_EQ(c.refit, 0);
    EXPECT_NEAR(depthAt(first, -1.5f, 1.5f), 10.0f, 1e-4f);
    EXPECT_NEAR(depthAt(second, -1.5f, 1.5f), 10.25f, 1e-4f);
}

// A cached mesh's hits are computed from its object-space triangles (whether it is placed once,
// a world-space geometry of the cache's top level, or twice, an instance), an uncached one used
// once is baked into world space: the texture footprint must come out the same, also under a
// non-rigid transform.
TEST(GeometryCache, CachedAndFlattenedMeshesGiveTheSameHitDifferentials) {
    SceneDesc s;
    MeshDesc plane = makePlane(1, 1);
    plane.cacheSlot = 1;
    plane.cacheVersion = 1;
    s.meshes = {plane};
    InstanceDesc in;
    in.mesh = 0;
    in.transform = glm::scale(Mat4(1), Vec3(2.0f, 3.0f, 1.0f));
    s.instances = {in};
    SceneDesc twice = s;
    twice.instances.push_back(in);
    twice.instances.back().transform = glm::translate(Mat4(1), Vec3(50, 0, 0)) * in.transform;
    GeometryCache cache, instanceCache;
    World once, instanced, flattened;
    build(once, s, &cache);
    build(instanced, twice, &instanceCache);
    build(flattened, s, nullptr);
    ASSERT_EQ(once.stats().embreeInstances, 0);
    ASSERT_EQ(instanced.stats().embreeInstances, 2);
    ASSERT_EQ(flattened.stats().embreeInstances, 0);
    Ray r;
    r.o = Vec3(0.3f, -0.4f, 5);
    r.d = Vec3(0, 0, -1);
    SurfaceHit b;
    ASSERT_TRUE(flattened.intersect(r, &b));
    ASSERT_TRUE(b.hasUv);
    EXPECT_GT(b.uvPerWorld, 0.0f);
    for (const World* w : {&once, &instanced}) {
        SurfaceHit a;
        ASSERT_TRUE(w->intersect(r, &a));
        ASSERT_TRUE(a.hasUv);
        EXPECT_NEAR(a.uvPerWorld, b.uvPerWorld, 1e-5f * b.uvPerWorld);
        EXPECT_NEAR(a.uv.x, b.uv.x, 1e-6f);
        EXPECT_NEAR(a.uv.y, b.uv.y, 1e-6f);
        EXPECT_NEAR(glm::dot(a.ns, b.ns), 1.0f, 1e-6f);
        EXPECT_FLOAT_EQ(a.t, b.t);
    }
}

// The cache's top level is kept between builds: a transform or point edit keeps each mesh's
// geometry there (its vertices written again and its BVH refitted, the others' kept as they
// were), new topology replaces only that mesh's, and a World that still traces the top level
// gets a new one built beside it.
TEST(GeometryCache, TheTopLevelKeepsEachMeshsGeometryAcrossTransformAndPointEdits) {
    GeometryCache cache;
    const Mat4 there = glm::translate(Mat4(1), Vec3(0.7f, 0.2f, -0.3f));
    auto w = std::make_unique<World>();
    GeometryCounts c = build(*w, twoMeshes(Mat4(1), 0, 1), &cache);
    const RTCScene top = w->embreeScenes().front();
    EXPECT_EQ(c.placedBuilt, 2);
    EXPECT_EQ(w->stats().embreeInstances, 0) << "meshes placed once are no instances";
    struct Edit {
        SceneDesc scene;
        const char* what;
    };
    for (const Edit& e : {Edit{twoMeshes(there, 0, 1), "the sphere moved"},
                          Edit{twoMeshes(there, -0.25f, 2), "the plane's points moved"}}) {
        SCOPED_TRACE(e.what);
        w.reset(); // as the delegate does before it builds the next World
        w = std::make_unique<World>();
        c = build(*w, e.scene, &cache);
        EXPECT_EQ(w->embreeScenes().front(), top);
        EXPECT_EQ(c.placedRefit, 1);
        EXPECT_EQ(c.placedKept, 1);
        EXPECT_EQ(c.placedBuilt, 0);
        World fresh;
        build(fresh, e.scene, nullptr);
        expectSameDepths(*w, fresh);
    }
    // Nothing changed: both kept.
    w.reset();
    w = std::make_unique<World>();
    c = build(*w, twoMeshes(there, -0.25f, 2), &cache);
    EXPECT_EQ(c.placedKept, 2);
    // A World still traces it: the next build makes its own.
    auto next = std::make_unique<World>();
    c = build(*next, twoMeshes(there, -0.25f, 2), &cache);
    EXPECT_NE(next->embreeScenes().front(), top);
    EXPECT_EQ(c.placedBuilt, 2);
    EXPECT_NEAR(depthAt(*w, -1.5f, 1.5f), 10.25f, 1e-4f);
    EXPECT_NEAR(depthAt(*next, -1.5f, 1.5f), 10.25f, 1e-4f);
    // New topology for the plane: its geometry alone is made again.
    w.reset();
    next.reset();
    SceneDesc s = twoMeshes(there, -0.25f, 3);
    s.meshes[1] = makePlane(4, 2);
    s.meshes[1].cacheSlot = 2;
    s.meshes[1].cacheVersion = 3;
    w = std::make_unique<World>();
    c = build(*w, s, &cache);
    EXPECT_EQ(c.placedBuilt, 1);
    EXPECT_EQ(c.placedKept, 1);
    World fresh;
    build(fresh, s, nullptr);
    expectSameDepths(*w, fresh);
}

// A World built with a cache traces two scenes: the kept one (meshes placed once) and its own
// (instances, and a mesh with a triangle shrunk to a point, which Debian's Embree cannot take
// in the kept scene's two-level build). Rays meet the nearest hit of both, one at a time and in
// packets, as in a World built from nothing.
TEST(GeometryCache, RaysMeetTheNearestHitOfTheKeptAndTheWorldsOwnScene) {
    SceneDesc s = twoMeshes(glm::translate(Mat4(1), Vec3(0.3f, 0, 0.2f)), 0, 1);
    // The plane twice (instances), once lower and away.
    InstanceDesc lower = s.instances[1];
    lower.transform = glm::translate(Mat4(1), Vec3(3, 0, -1));
    s.instances.push_back(lower);
    // A third mesh with a triangle at a point.
    MeshDesc pointy = makePlane(1, 1);
    pointy.faceVertexCounts.push_back(3);
    pointy.faceVertexIndices.insert(pointy.faceVertexIndices.end(), {2, 2, 2});
    pointy.cacheSlot = 3;
    pointy.cacheVersion = 1;
    s.meshes.push_back(pointy);
    InstanceDesc raised;
    raised.mesh = 2;
    // Over the sphere's right half, under its top: each scene has the nearest hit somewhere.
    raised.transform = glm::translate(Mat4(1), Vec3(0.8f, 0, 0.65f));
    s.instances.push_back(raised);
    GeometryCache cache;
    World cached, fresh;
    const GeometryCounts c = build(cached, s, &cache);
    build(fresh, s, nullptr);
    EXPECT_EQ(c.placedBuilt, 1) << "only the sphere is placed once in the kept scene";
    EXPECT_EQ(cached.stats().embreeInstances, 3) << "the plane twice, the pointy mesh";
    EXPECT_EQ(cached.embreeScenes().size(), 2u);
    expectSameDepths(cached, fresh);
    // Packets find what single rays do, in both Worlds; shadow rays too.
    std::vector<Ray> rays;
    for (float x = -1.5f; x <= 3.5f; x += 0.125f)
        for (float y = -1.5f; y <= 1.5f; y += 0.25f) {
            Ray r;
            r.o = Vec3(x + 0.0137f, y + 0.0071f, 10); // off the meshes' edges
            r.d = Vec3(0, 0, -1);
            rays.push_back(r);
        }
    std::vector<SurfaceHit> hits(rays.size());
    std::unique_ptr<bool[]> found(new bool[rays.size()]), blocked(new bool[rays.size()]);
    cached.intersectCoherent(rays.data(), int(rays.size()), hits.data(), found.get());
    cached.occludedCoherent(rays.data(), int(rays.size()), blocked.get());
    int onSphere = 0, onPlanes = 0, overSphere = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        SurfaceHit single;
        const bool hit = fresh.intersect(rays[i], &single);
        ASSERT_EQ(found[i], hit) << i;
        EXPECT_EQ(blocked[i], hit) << i;
        EXPECT_EQ(cached.occluded(rays[i]), hit) << i;
        if (!hit) continue;
        EXPECT_FLOAT_EQ(hits[i].t, single.t) << i;
        (hits[i].instance == 0 ? onSphere : onPlanes)++;
        overSphere += hits[i].instance == 3; // the raised mesh
    }
    EXPECT_GT(onSphere, 10);
    EXPECT_GT(onPlanes, 100);
    EXPECT_GT(overSphere, 10);
}

// Tangents are built only for meshes with a tangent-space normal map, and closedness found only
// for meshes with skin (each costs as much as triangulating a finely tessellated shape): a
// cached mesh built without them gets them, the same as a mesh built with them, when a material
// edit makes them needed, without a rebuild.
TEST(GeometryCache, TangentsAndClosednessAreFoundOnlyForMeshesThatNeedThem) {
    SceneDesc s = twoMeshes(Mat4(1), 0, 1);
    MaterialDesc plain;
    s.materials = {plain, plain};
    s.meshes[0].material = 0;
    s.meshes[1].material = 1;
    GeometryCache cache;
    // What the cache holds for a mesh of the scene (the same slot and version: reused), asking
    // for nothing more.
    auto held = [&](MeshDesc d) {
        d.needsTangents = false;
        GeometryCounts counts;
        auto mesh = cache.acquire(d, counts);
        EXPECT_EQ(counts.reused, 1);
        return mesh;
    };
    {
        World w;
        build(w, s, &cache);
        for (const MeshDesc& d : s.meshes) {
            const auto mesh = held(d);
            EXPECT_TRUE(mesh->tri.tangents.empty()) << d.name;
            EXPECT_FALSE(mesh->closed.has_value()) << d.name;
        }
    }
    // The plane gets a tangent-space normal map (its file is missing: the map is its fallback,
    // but the material still reads tangents), the sphere skin.
    s.textures.push_back(TextureRef{"no-such-normal-map.png"});
    s.materials[1].normal.texture = 0;
    s.materials[0] = MaterialDesc::defaultSkin();
    World w;
    const GeometryCounts c = build(w, s, &cache);
    EXPECT_EQ(c.reused, 2) << "no mesh is rebuilt for a material edit";
    const auto plane = held(s.meshes[1]), sphere = held(s.meshes[0]);
    EXPECT_EQ(plane->tri.tangents, buildTriMesh(s.meshes[1]).tangents);
    EXPECT_FALSE(plane->closed.has_value());
    EXPECT_TRUE(sphere->tri.tangents.empty());
    ASSERT_TRUE(sphere->closed.has_value());
    EXPECT_TRUE(*sphere->closed);
    EXPECT_TRUE(w.openSkinMeshes().empty());
    // A mesh that is skin and open is reported, the first time it is skin too.
    s.materials[1] = MaterialDesc::defaultSkin();
    World open;
    build(open, s, &cache);
    EXPECT_EQ(open.openSkinMeshes(), std::vector<std::string>{s.meshes[1].name});
}
