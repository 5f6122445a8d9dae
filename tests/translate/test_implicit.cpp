// Implicit surfaces (UsdGeom Sphere, Cylinder, Cone, Capsule and their _1 forms) through the
// translation layer: the engine's tessellation against the analytic shapes, and their
// silhouettes traced through a World against the analytic outline.
#include "plugin/translate.h"

#include "render/camera.h"
#include "render/trimesh.h"
#include "render/world.h"

#include <glm/gtc/matrix_transform.hpp>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

using namespace dermis;
using namespace dermis::hydra;

namespace {

using Kind = ImplicitSurfaceInput::Kind;

bool anyWarningHas(const std::vector<std::string>& w, const std::string& s) {
    for (const std::string& m : w)
        if (m.find(s) != std::string::npos) return true;
    return false;
}

// The analytic profile of a shape in the (rho, z) half-plane of its spine: segments and arcs
// (UsdGeom's definitions; a capsule's caps are tangent to its side, as UsdGeomCapsule_1 says).
struct Profile {
    struct Segment {
        Vec2 a, b;
    };
    struct Arc {
        Vec2 centre;
        float radius, from, to; // latitudes, radians
    };
    std::vector<Segment> segments;
    std::vector<Arc> arcs;
    float largestRadius = 0;

    float distance(Vec2 q) const {
        float d = kInfinity;
        for (const Segment& s : segments) {
            const Vec2 ab = s.b - s.a;
            const float t = std::clamp(glm::dot(q - s.a, ab) / glm::dot(ab, ab), 0.0f, 1.0f);
            d = std::min(d, glm::length(q - (s.a + t * ab)));
        }
        for (const Arc& a : arcs) {
            const Vec2 v = q - a.centre;
            const float lat = std::atan2(v.y, v.x);
            if (lat >= a.from && lat <= a.to) d = std::min(d, std::abs(glm::length(v) - a.radius));
            for (float end : {a.from, a.to})
                d = std::min(
                    d, glm::length(q - (a.centre + a.radius * Vec2(std::cos(end), std::sin(end)))));
        }
        return d;
    }
    // Points along the outline with their outward normals, `n` per piece.
    std::vector<std::pair<Vec2, Vec2>> samples(int n) const {
        std::vector<std::pair<Vec2, Vec2>> out;
        for (const Segment& s : segments) {
            const Vec2 t = glm::normalize(s.b - s.a), normal(t.y, -t.x);
            for (int k = 1; k < n; ++k)
                out.push_back({s.a + (s.b - s.a) * (float(k) / n), normal});
        }
        for (const Arc& a : arcs)
            for (int k = 1; k < n; ++k) {
                const float lat = a.from + (a.to - a.from) * float(k) / n;
                const Vec2 dir(std::cos(lat), std::sin(lat));
                out.push_back({a.centre + a.radius * dir, dir});
            }
        return out;
    }
};

struct Shape {
    const char* name;
    ImplicitSurfaceInput input;
    Profile profile;
};

// A shape's input: radii absent where negative (the schema's own then apply).
ImplicitSurfaceInput shapeInput(Kind kind, double radius, double bottom, double top, double height,
                                const char* axis) {
    ImplicitSurfaceInput in;
    in.kind = kind;
    auto set = [](std::optional<double>& field, double v) {
        if (v >= 0) field = v;
    };
    set(in.radius, radius);
    set(in.radiusBottom, bottom);
    set(in.radiusTop, top);
    set(in.height, height);
    in.axis = axis;
    return in;
}

std::vector<Shape> shapes() {
    const float half = 1.5707963f;
    std::vector<Shape> out;
    out.push_back({"sphere",
                   shapeInput(Kind::Sphere, 1.5, -1, -1, -1, ""),
                   {{}, {{Vec2(0), 1.5f, -half, half}}, 1.5f}});
    out.push_back(
        {"cylinder",
         shapeInput(Kind::Cylinder, 1, -1, -1, 3, "X"),
         {{{{0, -1.5f}, {1, -1.5f}}, {{1, -1.5f}, {1, 1.5f}}, {{1, 1.5f}, {0, 1.5f}}}, {}, 1}});
    out.push_back({"Cylinder_1",
                   shapeInput(Kind::Cylinder, -1, 1, 0.4, 2, "Y"),
                   {{{{0, -1}, {1, -1}}, {{1, -1}, {0.4f, 1}}, {{0.4f, 1}, {0, 1}}}, {}, 1}});
    out.push_back({"cone",
                   shapeInput(Kind::Cone, 1, -1, -1, 2, "Z"),
                   {{{{0, -1}, {1, -1}}, {{1, -1}, {0, 1}}}, {}, 1}});
    out.push_back({"capsule",
                   shapeInput(Kind::Capsule, 0.5, -1, -1, 1, "Y"),
                   {{{{0.5f, -0.5f}, {0.5f, 0.5f}}},
                    {{Vec2(0, -0.5f), 0.5f, -half, 0}, {Vec2(0, 0.5f), 0.5f, 0, half}},
                    0.5f}});
    // Caps of different radii, tangent to the side: centres moved along the spine by the slope.
    const float slope = 0.25f, join = std::atan(slope), grow = std::sqrt(1 + slope * slope);
    out.push_back({"Capsule_1",
                   shapeInput(Kind::Capsule, -1, 0.8, 0.3, 2, "X"),
                   {{{{0.8f, -1}, {0.3f, 1}}},
                    {{Vec2(0, -1 - slope * 0.8f), 0.8f * grow, -half, join},
                     {Vec2(0, 1 - slope * 0.3f), 0.3f * grow, join, half}},
                    0.8f * grow}});
    return out;
}

// The index of the spine axis, and a point's (rho, z) about it.
int spineOf(const std::string& axis) {
    return axis == "X" ? 0 : axis == "Y" ? 1 : 2;
}
Vec2 profilePoint(const Vec3& p, int spine) {
    const float a = p[(spine + 1) % 3], b = p[(spine + 2) % 3];
    return Vec2(std::sqrt(a * a + b * b), p[spine]);
}

MeshResult translate(const ImplicitSurfaceInput& shape, const std::string& name = "/World/S") {
    MeshInput in;
    in.name = name;
    in.implicitSurface = shape;
    return translateMesh(in);
}

// The largest distance from the shape of the triangles' centres and edge midpoints (where an
// inscribed tessellation is furthest from a convex shape).
float largestDistance(const TriMesh& tri, const Shape& shape) {
    const int spine = spineOf(shape.input.axis);
    float worst = 0;
    for (size_t t = 0; t < tri.triangleCount(); ++t) {
        const Vec3 a = tri.positions[tri.indices[3 * t]], b = tri.positions[tri.indices[3 * t + 1]],
                   c = tri.positions[tri.indices[3 * t + 2]];
        for (const Vec3& q : {(a + b + c) / 3.0f, (a + b) / 2.0f, (b + c) / 2.0f, (c + a) / 2.0f})
            worst = std::max(worst, shape.profile.distance(profilePoint(q, spine)));
    }
    return worst;
}

} // namespace

TEST(ImplicitSurfaces, TrianglesStayWithinTheChordErrorOfTheAnalyticShape) {
    for (const Shape& shape : shapes()) {
        SCOPED_TRACE(shape.name);
        const MeshResult r = translate(shape.input);
        ASSERT_TRUE(r.renderable);
        EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
        EXPECT_TRUE(isClosedSurface(r.mesh)) << "the tessellation has a crack or a hole";
        const TriMesh tri = buildTriMesh(r.mesh);
        ASSERT_GT(tri.triangleCount(), 100u);
        const int spine = spineOf(shape.input.axis);
        const float bound = kImplicitChordError * shape.profile.largestRadius;
        float vertexError = 0;
        for (const Vec3& p : tri.positions)
            vertexError = std::max(vertexError, shape.profile.distance(profilePoint(p, spine)));
        const float triangleError = largestDistance(tri, shape);
        for (size_t t = 0; t < tri.triangleCount(); ++t) {
            const Vec3 a = tri.positions[tri.indices[3 * t]],
                       b = tri.positions[tri.indices[3 * t + 1]],
                       c = tri.positions[tri.indices[3 * t + 2]];
            // Outward: every shape is convex about the origin.
            ASSERT_GT(glm::dot(glm::cross(b - a, c - a), a + b + c), 0.0f)
                << "triangle " << t << " faces inwards";
        }
        EXPECT_LT(vertexError, 1e-5f * shape.profile.largestRadius) << "a vertex is off the shape";
        EXPECT_LE(triangleError, bound * 1.001f + 1e-6f)
            << "the triangles stray " << triangleError / shape.profile.largestRadius
            << " x the radius from the shape";
        // Shading normals are the shape's own (on a sphere, radial).
        if (shape.input.kind == Kind::Sphere) {
            for (size_t k = 0; k < tri.indices.size(); k += 97)
                ASSERT_GT(glm::dot(tri.normals[k], glm::normalize(tri.positions[tri.indices[k]])),
                          0.99999f);
        }
    }
}

// The silhouette seen across the spine is the profile: rays a hair outside it miss, rays inside
// by the chord error hit (the tessellation, inscribed in a convex shape, lies between the two).
TEST(ImplicitSurfaces, SilhouettesFollowTheAnalyticOutline) {
    for (const Shape& shape : shapes()) {
        SCOPED_TRACE(shape.name);
        const MeshResult r = translate(shape.input);
        ASSERT_TRUE(r.renderable);
        SceneDesc scene;
        scene.meshes.push_back(r.mesh);
        scene.instances.push_back(InstanceDesc{});
        World world;
        std::string error;
        ASSERT_TRUE(world.build(scene, WorldOptions{}, &error)) << error;
        const int spine = spineOf(shape.input.axis);
        // The view: along the axis after the spine, so that the spine lies across the image.
        const int view = (spine + 2) % 3, across = (spine + 1) % 3;
        const float R = shape.profile.largestRadius;
        int checked = 0;
        for (const auto& [point, normal] : shape.profile.samples(400)) {
            if (point.x < 1e-3f * R) continue; // on the spine: no outline there
            for (const float side : {-1.0f, 1.0f}) {
                for (const bool inside : {true, false}) {
                    const Vec2 q = point + normal * (inside ? -1.05f * kImplicitChordError * R
                                                            : 0.05f * kImplicitChordError * R);
                    Ray ray;
                    ray.o = ray.d = Vec3(0);
                    ray.o[spine] = q.y;
                    ray.o[across] = side * q.x;
                    ray.o[view] = 10 * R;
                    ray.d[view] = -1;
                    SurfaceHit hit;
                    ASSERT_EQ(world.intersect(ray, &hit), inside)
                        << "a ray " << (inside ? "inside" : "outside") << " the outline at rho "
                        << point.x << ", z " << point.y << " " << (inside ? "misses" : "hits");
                    ++checked;
                }
            }
        }
        EXPECT_GT(checked, 1000);
    }
}

TEST(ImplicitSurfaces, SchemaFallbacksAndBadParametersAreReported) {
    ImplicitSurfaceInput sphere;
    sphere.kind = Kind::Sphere; // radius absent: UsdGeomSphere's 1
    MeshResult r = translate(sphere);
    ASSERT_TRUE(r.renderable);
    float largest = 0;
    for (const Vec3& p : r.mesh.positions)
        largest = std::max(largest, glm::length(p));
    EXPECT_NEAR(largest, 1.0f, 1e-5f);

    ImplicitSurfaceInput capsule;
    capsule.kind = Kind::Capsule; // UsdGeomCapsule's radius 0.5 and height 1: 2 long on z
    r = translate(capsule);
    float top = 0;
    for (const Vec3& p : r.mesh.positions)
        top = std::max(top, p.z);
    EXPECT_NEAR(top, 1.0f, 1e-5f);

    ImplicitSurfaceInput bad = sphere;
    bad.radius = std::nan("");
    bad.axis = "W";
    r = translate(bad, "/World/Bad");
    EXPECT_TRUE(r.renderable);
    EXPECT_TRUE(anyWarningHas(r.warnings, "implicit surface '/World/Bad': radius nan"));
    EXPECT_TRUE(anyWarningHas(r.warnings, "axis 'W' is not X, Y or Z"));
    for (const Vec3& p : r.mesh.positions)
        ASSERT_TRUE(isFinite(p));

    ImplicitSurfaceInput flat = sphere;
    flat.radius = 0;
    r = translate(flat, "/World/Flat");
    EXPECT_FALSE(r.renderable);
    EXPECT_TRUE(anyWarningHas(r.warnings, "its radius is 0; not rendered"));

    ImplicitSurfaceInput huge = sphere;
    huge.radius = 1e300;
    r = translate(huge, "/World/Huge");
    EXPECT_TRUE(anyWarningHas(r.warnings, "radius"));
    for (const Vec3& p : r.mesh.positions)
        ASSERT_TRUE(isFinite(p));
}

TEST(ImplicitSurfaces, OnlyConstantPrimvarsApplyAndTheShapeHasItsOwnUvs) {
    MeshInput in;
    in.name = "/World/Ball";
    in.implicitSurface.kind = Kind::Sphere;
    // What UsdImaging's scene delegate hands over for it: its coarse mesh, which is not used.
    in.points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    in.faceVertexCounts = {3};
    in.faceVertexIndices = {0, 1, 2};
    in.primvars["displayColor"] = {Interpolation::Constant, 3, {0.2f, 0.5f, 0.8f}, "color3f[]"};
    in.primvars["mask"] = {Interpolation::Vertex, 1, {0, 1, 0.5f}, "float[]"};
    const MeshResult r = translateMesh(in);
    ASSERT_TRUE(r.renderable);
    EXPECT_GT(r.mesh.faceVertexCounts.size(), 1000u) << "the host's coarse mesh was rendered";
    EXPECT_FLOAT_EQ(r.displayColor.y, 0.5f);
    EXPECT_TRUE(anyWarningHas(r.warnings, "primvar(s) 'mask' vary over the host's coarse"));
    const UvSet* st = chooseUvSet(r, "st");
    ASSERT_NE(st, nullptr);
    EXPECT_EQ(st->uvs.size(), r.mesh.positions.size());
    EXPECT_EQ(r.mesh.normals.size(), r.mesh.positions.size());
}

// For a view, a shape is tessellated to within a quarter pixel on screen where it is nearest the
// camera (a dicing camera), with a power of two of segments from 16 so that small camera moves
// keep it: coarser further away, never finer than without a view; the finest where it cannot
// tell (no view, the camera inside, a transform that is not finite).
TEST(ImplicitSurfaces, TessellationForAViewStaysWithinAQuarterPixel) {
    const int finest = implicitSegments(shapes()[0].input, {Mat4(1)}, ImplicitView{});
    EXPECT_EQ(finest, 224) << "the segments kImplicitChordError needs";
    for (const Shape& shape : shapes()) {
        SCOPED_TRACE(shape.name);
        ImplicitView view;
        view.width = 640;
        view.height = 480;
        int previous = finest + 1;
        for (const float distance : {4.0f, 12.0f, 40.0f, 160.0f, 2000.0f}) {
            const Vec3 eye = glm::normalize(Vec3(1, 0.5f, 2)) * distance;
            view.camera.cameraToWorld = glm::inverse(glm::lookAt(eye, Vec3(0), Vec3(0, 1, 0)));
            view.camera.verticalFovDegrees = 30;
            ImplicitSurfaceInput input = shape.input;
            input.segments = implicitSegments(input, {Mat4(1)}, view);
            const int n = input.segments;
            EXPECT_TRUE(n == finest || (n >= 16 && (n & (n - 1)) == 0)) << n << " segments";
            EXPECT_LE(n, previous) << "further is never finer";
            previous = n;
            const MeshResult r = translate(input);
            const TriMesh tri = buildTriMesh(r.mesh);
            float nearest = kInfinity;
            for (const Vec3& p : tri.positions)
                nearest = std::min(nearest, glm::length(p - eye));
            const Camera camera(view.camera, view.width, view.height);
            const float pixels = largestDistance(tri, shape) / camera.pixelSizeAt(nearest);
            EXPECT_LE(pixels, kImplicitPixelError)
                << "at " << distance << " units, " << n << " segments";
        }
        EXPECT_LT(previous, finest) << "far away, coarser than the finest";
    }
    // The nearest placement decides; scale counts; what cannot be judged gets the finest.
    const ImplicitSurfaceInput sphere = shapes()[0].input;
    ImplicitView view;
    view.width = view.height = 512;
    view.camera.cameraToWorld = glm::inverse(glm::lookAt(Vec3(0, 0, 100), Vec3(0), Vec3(0, 1, 0)));
    const Mat4 far = glm::translate(Mat4(1), Vec3(0, 0, -500)),
               near = glm::translate(Mat4(1), Vec3(0, 0, 80));
    EXPECT_EQ(implicitSegments(sphere, {far, near}, view), implicitSegments(sphere, {near}, view));
    EXPECT_EQ(implicitSegments(sphere, {near, far}, view), implicitSegments(sphere, {near}, view));
    EXPECT_LT(implicitSegments(sphere, {far}, view), implicitSegments(sphere, {near}, view));
    EXPECT_GT(implicitSegments(sphere, {glm::scale(far, Vec3(8))}, view),
              implicitSegments(sphere, {far}, view));
    const Mat4 around = glm::scale(Mat4(1), Vec3(200)); // the camera inside
    EXPECT_EQ(implicitSegments(sphere, {around}, view), finest);
    Mat4 broken = far;
    broken[3].x = std::nanf("");
    EXPECT_EQ(implicitSegments(sphere, {broken}, view), finest);
    ImplicitSurfaceInput bad = sphere;
    bad.radius = -1;
    EXPECT_EQ(implicitSegments(bad, {far}, view), finest);
    // Orthographic: the same pixel size at every distance.
    view.camera.orthographic = true;
    view.camera.useScreenWindow = true;
    view.camera.screenMin = Vec2(-10);
    view.camera.screenMax = Vec2(10);
    EXPECT_EQ(implicitSegments(sphere, {far}, view), implicitSegments(sphere, {near}, view));
}
