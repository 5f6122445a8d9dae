// GeometryCache: what a World build reuses, refits and builds, and that the result traces like
// a World built from nothing.
#include "render/geometry_cache.h"
#include "render/primitives.h"
#include "render/world.h"

#include <glm/gtc/matrix_transform.hpp>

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

// A cached mesh is an instance (object-space triangles), an uncached one used once is baked into
// world space: the texture footprint must come out the same, also under a non-rigid transform.
TEST(GeometryCache, InstancedAndFlattenedMeshesGiveTheSameHitDifferentials) {
    SceneDesc s;
    MeshDesc plane = makePlane(1, 1);
    plane.cacheSlot = 1;
    plane.cacheVersion = 1;
    s.meshes = {plane};
    InstanceDesc in;
    in.mesh = 0;
    in.transform = glm::scale(Mat4(1), Vec3(2.0f, 3.0f, 1.0f));
    s.instances = {in};
    GeometryCache cache;
    World instanced, flattened;
    build(instanced, s, &cache);
    build(flattened, s, nullptr);
    ASSERT_EQ(instanced.stats().embreeInstances, 1);
    ASSERT_EQ(flattened.stats().embreeInstances, 0);
    Ray r;
    r.o = Vec3(0.3f, -0.4f, 5);
    r.d = Vec3(0, 0, -1);
    SurfaceHit a, b;
    ASSERT_TRUE(instanced.intersect(r, &a));
    ASSERT_TRUE(flattened.intersect(r, &b));
    ASSERT_TRUE(a.hasUv && b.hasUv);
    EXPECT_GT(b.uvPerWorld, 0.0f);
    EXPECT_NEAR(a.uvPerWorld, b.uvPerWorld, 1e-5f * b.uvPerWorld);
    EXPECT_NEAR(a.uv.x, b.uv.x, 1e-6f);
    EXPECT_NEAR(a.uv.y, b.uv.y, 1e-6f);
    EXPECT_NEAR(glm::dot(a.ns, b.ns), 1.0f, 1e-6f);
}
