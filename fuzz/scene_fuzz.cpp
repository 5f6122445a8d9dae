// The engine's scene build from an arbitrary mesh (NaN/Inf, huge and tiny coordinates,
// out-of-range counts and indices, degenerate and non-manifold faces, creases, holes,
// subdivision), placed by arbitrary transforms, then 16 camera paths and a few rays from a light.
//
// Input layout (every field reads as zero past the end of the input):
//   header   flags (bit 6: per-face materials, bit 7: one face material too many), subdivision
//            scheme / level / boundary / fvar, weld, materials (and their shading modes),
//            instance count and their transforms (the selector's bits 2 to 4: light-linking
//            groups), lights, camera (the selector's high bits: the lights' link groups)
//   mesh     vertex count, positions, face count, face sizes, indices, optional normals, uvs,
//            tangents, colours (per vertex, per corner, constant or a mismatched size), hole
//            faces, crease pairs with sharpness, corners with sharpness
#include "fuzz_common.h"

#include "core/rng.h"
#include "render/framing.h"
#include "render/primitives.h"
#include "render/renderer.h"

#include <glm/gtc/matrix_transform.hpp>

#include <cstdio>
#include <cstdlib>

using namespace dermis;
using fuzz::ByteReader;

namespace {

Mat4 readTransform(ByteReader& in) {
    switch (in.u8() % 8) {
    case 0:
        return Mat4(1);
    case 1:
        return glm::translate(Mat4(1), in.vec3());
    case 2:
        return glm::scale(Mat4(1), Vec3(in.coord()));
    case 3: {
        Mat4 m(1);
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r)
                m[c][r] = in.coord();
        return m;
    }
    case 4: {
        const float angle = in.coord();
        const Vec3 axis = safeNormalize(in.vec3(), Vec3(0, 0, 1));
        return glm::translate(Mat4(1), in.vec3()) * glm::rotate(Mat4(1), angle, axis);
    }
    case 5:
        return glm::scale(Mat4(1), in.vec3()); // possibly singular or mirrored
    case 6: {                                  // projective: must be refused
        Mat4 m(1);
        for (int c = 0; c < 4; ++c)
            m[c][3] = in.coord();
        return m;
    }
    default:
        return glm::scale(Mat4(1), Vec3(in.coord() * 1e-20f)); // tiny
    }
}

template <class T, class Read>
std::vector<T> readAttribute(ByteReader& in, uint8_t sel, size_t perVertex, size_t perCorner,
                             Read read) {
    size_t n = 0;
    switch (sel % 5) {
    case 0:
        return {};
    case 1:
        n = perVertex;
        break;
    case 2:
        n = perCorner;
        break;
    case 3:
        n = 1;
        break; // constant
    default:
        n = in.u8() % 8;
        break; // a size that matches nothing (or both by chance)
    }
    std::vector<T> out(n);
    for (T& v : out)
        v = read();
    return out;
}

MeshDesc readMesh(ByteReader& in, uint8_t subdiv, uint8_t attrSel) {
    MeshDesc m;
    m.name = "fuzz";
    m.scheme = SubdivScheme(subdiv % 4);
    m.refineLevel = (subdiv >> 2) % 3;
    m.boundary = BoundaryInterpolation(((subdiv >> 4) & 3) % 3);
    m.weldUvSeams = (subdiv & 0x40) != 0;
    const uint8_t fvar = in.u8();
    m.fvarInterpolation = FVarInterpolation(fvar % 6);
    m.normalsFaceVarying = fvar & 0x08;
    m.uvsFaceVarying = fvar & 0x10;
    m.tangentsFaceVarying = fvar & 0x20;
    const bool colorsFaceVarying = fvar & 0x40;

    const int nv = in.u8() % 48;
    m.positions.resize(nv);
    for (Vec3& p : m.positions)
        p = in.vec3();
    const int nf = in.u8() % 40;
    size_t corners = 0;
    for (int f = 0; f < nf; ++f) {
        const uint8_t k = in.u8();
        int c;
        if (k < 160)
            c = 3;
        else if (k < 208)
            c = 4;
        else if (k < 248)
            c = k % 9; // 0 to 8: too few, pentagons and up
        else if (k == 248)
            c = -1;
        else if (k == 249)
            c = std::numeric_limits<int>::max();
        else if (k == 250)
            c = std::numeric_limits<int>::min();
        else
            c = int(in.u32());
        m.faceVertexCounts.push_back(c);
        corners += size_t(std::clamp(c, 0, 16));
    }
    // Usually exactly the indices the counts ask for; sometimes a few short or too many.
    const uint8_t slack = in.u8();
    if (slack >= 224)
        corners = corners > size_t(slack % 8) ? corners - slack % 8 : 0;
    else if (slack >= 192)
        corners += slack % 8;
    m.faceVertexIndices.resize(corners);
    for (int& i : m.faceVertexIndices)
        i = in.index(nv);

    const auto unit3 = [&] { return in.vec3(); };
    m.normals = readAttribute<Vec3>(in, attrSel, nv, corners, unit3);
    m.uvs = readAttribute<Vec2>(in, attrSel >> 3, nv, corners, [&] {
        const float u = in.coord();
        return Vec2(u, in.coord());
    });
    if (attrSel & 0x40) {
        m.tangents = readAttribute<Vec4>(in, in.u8(), nv, corners, [&] {
            const Vec3 t = in.vec3();
            return Vec4(t, in.coord());
        });
    }
    if (attrSel & 0x80) {
        // The vertex colours, and two primvars made from the points (per vertex, at times in the
        // colours' slot again, and per corner, NaN where an index is out of range): more
        // face-varying channels through refinement, from no bytes of their own, so that older
        // inputs keep their meaning.
        MeshPrimvar colors{kVertexColorSlot, {}, colorsFaceVarying};
        for (const RGB& c : readAttribute<RGB>(in, in.u8(), nv, corners, unit3))
            colors.values.emplace_back(c, 0);
        MeshPrimvar points{fvar & 0x80 ? kVertexColorSlot : 2, {}, false};
        for (const Vec3& p : m.positions)
            points.values.emplace_back(p, 1);
        MeshPrimvar perCorner{3, {}, true};
        for (int v : m.faceVertexIndices)
            perCorner.values.push_back(v >= 0 && v < nv ? Vec4(m.positions[size_t(v)], float(v))
                                                        : Vec4(NAN));
        m.primvars = {colors, points, perCorner};
    }

    const int holes = in.u8() % 4;
    for (int i = 0; i < holes; ++i)
        m.holeFaces.push_back(in.index(nf));
    const int creases = in.u8() % 8;
    for (int i = 0; i < creases; ++i) {
        m.creaseIndices.push_back(in.index(nv));
        m.creaseIndices.push_back(in.index(nv));
        if (in.u8() & 1) m.creaseSharpness.push_back(in.coord()); // else the default (10)
    }
    if (in.u8() & 1) m.creaseIndices.push_back(in.index(nv)); // an odd count
    const int cornerCount = in.u8() % 4;
    for (int i = 0; i < cornerCount; ++i) {
        m.cornerIndices.push_back(in.index(nv));
        m.cornerSharpness.push_back(in.coord());
    }
    return m;
}

// Material parameters stay in their documented ranges: this target is about geometry.
MaterialDesc readMaterial(ByteReader& in) {
    const uint8_t kind = in.u8();
    MaterialDesc m = kind & 1 ? MaterialDesc::defaultSkin() : MaterialDesc::fallback();
    m.roughness.value = in.unit();
    if (kind & 2) m.metallic.value = in.unit();
    if (kind & 4) m.opacity.value = in.unit();
    if (kind & 8) m.opacityThreshold = in.unit();
    if (kind & 16) m.emissiveColor.value = RGB(in.unit(), in.unit(), in.unit());
    m.doubleSided = !(kind & 32);
    if (kind & 64) {
        m.lobe2Weight = in.unit();
        m.roughness2 = in.unit();
    }
    // Any mode: the random walk, and the dipole's and hybrid's irradiance caches, on this
    // geometry.
    if (kind & 128) m.shadingMode = ShadingMode(in.u8() % kShadingModeCount);
    return m;
}

void checkHit(const SurfaceHit& h, const char* what) {
    if (!(h.t >= 0) || std::isnan(h.t))
        fuzz::fail(std::string(what) + ": hit distance " + std::to_string(h.t));
    for (const Vec3* v : {&h.ng, &h.ns})
        if (!isFinite(*v) || std::abs(glm::length(*v) - 1.0f) > 1e-3f)
            fuzz::fail(std::string(what) + ": a hit normal is not a unit vector");
    if (!isFinite(Vec3(h.tangent))) fuzz::fail(std::string(what) + ": a non-finite hit tangent");
}

} // namespace

int dermisFuzzOneScene(const uint8_t* data, size_t size) {
    fuzz::init();
    ByteReader in(data, size);
    const uint8_t flags = in.u8();
    const uint8_t subdiv = in.u8();
    const uint8_t attrSel = in.u8();

    SceneDesc scene;
    scene.materials.push_back(readMaterial(in));
    scene.materials.push_back(readMaterial(in));
    const int instances = 1 + in.u8() % 3; // more than one: an Embree instance
    std::vector<InstanceDesc> placements;
    for (int i = 0; i < instances; ++i) {
        InstanceDesc inst;
        inst.transform = readTransform(in);
        const uint8_t sel = in.u8();
        inst.material = sel % 4 == 3 ? 7 : int(sel % 4) - 1; // -1, 0, 1 or out of range
        inst.primId = uint32_t(i);
        inst.instanceId = uint32_t(i);
        inst.visibleToCamera = !(sel & 0x80);
        inst.lightGroups = (sel >> 2) & 7u; // light-linking groups 0 to 2
        placements.push_back(inst);
    }
    // Lights: a sphere (a point when its radius is 0) at a fuzzed place, a distant light, and
    // optionally a dome.
    LightDesc sphere;
    sphere.type = LightType::Sphere;
    const Vec3 lightPos = in.vec3();
    sphere.transform = glm::translate(Mat4(1), lightPos);
    sphere.radius = in.u8() < 128 ? 0.0f : in.coord();
    sphere.intensity = 1 + in.u8() / 16.0f;
    sphere.normalize = flags & 1;
    scene.lights.push_back(sphere);
    LightDesc sun;
    sun.type = LightType::Distant;
    const Vec3 sunDir = safeNormalize(in.vec3(), Vec3(0, 0, 1));
    const Frame sf(sunDir);
    sun.transform = Mat4(Vec4(sf.t, 0), Vec4(sf.b, 0), Vec4(sunDir, 0), Vec4(0, 0, 0, 1));
    sun.angleDegrees = in.unit() * 10;
    scene.lights.push_back(sun);
    if (flags & 2) {
        LightDesc dome;
        dome.type = LightType::Dome;
        dome.intensity = in.unit();
        scene.lights.push_back(dome);
    }
    const uint8_t cameraSel = in.u8();
    // Light linking from the camera byte's high bits: groups -1 (all) to 2, or out of range.
    auto linkGroup = [](int v) { return v == 4 ? kMaxLightGroups + 9 : v - 1; };
    for (LightDesc& l : scene.lights) {
        l.lightLinkGroup = linkGroup((cameraSel >> 2) % 5);
        l.shadowLinkGroup = linkGroup((cameraSel >> 5) % 5);
    }
    const Vec3 eye = in.vec3(), target = in.vec3();
    const float fov = in.coord();

    scene.meshes.push_back(readMesh(in, subdiv, attrSel));
    scene.meshes[0].material = int(in.u8() % 3) - 1;
    if (flags & 64) { // per-face materials (GeomSubsets): -1, 0, 1 and out of range, by face
        const size_t faces = scene.meshes[0].faceVertexCounts.size();
        for (size_t f = 0; f < faces + (flags & 128 ? 1 : 0); ++f) // a face too many at times
            scene.meshes[0].faceMaterials.push_back(int(f % 5) - 2);
    }
    for (InstanceDesc& inst : placements)
        scene.instances.push_back(inst);
    if (flags & 4) { // a floor to cast shadows on, and to share the BVH with
        scene.meshes.push_back(makePlane(20, 2));
        InstanceDesc floor;
        floor.mesh = 1;
        floor.transform = glm::translate(Mat4(1), Vec3(0, 0, -3));
        scene.instances.push_back(floor);
    }
    if (flags & 8) { // a placement of a mesh that does not exist
        InstanceDesc bad;
        bad.mesh = flags & 16 ? -1 : 5;
        scene.instances.push_back(bad);
    }

    std::string error;
    WorldOptions wo;
    GeometryCache cache;
    if (flags & 32) {
        // The change-tracking path: an earlier version of the scene (the first mesh's points
        // halved, so the same triangles) built through a cache, whose BVH is then refitted to
        // this version's points (NaN and huge ones included).
        for (size_t i = 0; i < scene.meshes.size(); ++i) {
            scene.meshes[i].cacheSlot = i + 1;
            scene.meshes[i].cacheVersion = i == 0 ? 2 : 1;
        }
        SceneDesc earlier = scene;
        earlier.meshes[0].cacheVersion = 1;
        for (Vec3& p : earlier.meshes[0].positions)
            p *= 0.5f;
        wo.cache = &cache;
        World first;
        if (!first.build(earlier, wo, &error)) fuzz::fail("World::build failed: " + error);
    }
    World world;
    if (!world.build(scene, wo, &error)) fuzz::fail("World::build failed: " + error);

    CameraDesc cd;
    if (cameraSel % 3 == 0) {
        cd = frameBounds(world.boundsMin(), world.boundsMax(), 40, 1);
    } else {
        cd.cameraToWorld = lookAt(eye, target, Vec3(0, 1, 0));
        cd.verticalFovDegrees = fov;
        cd.orthographic = cameraSel % 3 == 2;
        cd.nearClip = 0;
    }
    // DERMIS_FUZZ_VERBOSE=1: what the input decoded to (for writing seeds and reading findings).
    static const bool verbose = std::getenv("DERMIS_FUZZ_VERBOSE") != nullptr;
    int hits = 0;
    if (verbose) {
        const MeshDesc& m = scene.meshes[0];
        std::fprintf(
            stderr,
            "scene: %zu vertices, %zu faces, %zu indices, scheme %d level %d, %zu creases, "
            "%zu holes; world: %d instances (%d Embree instances), %zu -> %zu triangles, %d "
            "lights\n",
            m.positions.size(), m.faceVertexCounts.size(), m.faceVertexIndices.size(),
            int(m.scheme), m.refineLevel, m.creaseSharpness.size(), m.holeFaces.size(),
            world.stats().instances, world.stats().embreeInstances, world.stats().inputTriangles,
            world.stats().outputTriangles, world.stats().lights);
        for (const InstanceDesc& inst : scene.instances) {
            std::fprintf(stderr, "  instance of mesh %d:", inst.mesh);
            for (int c = 0; c < 4; ++c)
                std::fprintf(stderr, " [%.9g %.9g %.9g %.9g]", inst.transform[c][0],
                             inst.transform[c][1], inst.transform[c][2], inst.transform[c][3]);
            std::fprintf(stderr, " det %g\n", glm::determinant(Mat3(inst.transform)));
        }
        for (const Vec3& p : m.positions)
            std::fprintf(stderr, "  v %g %g %g\n", p.x, p.y, p.z);
        size_t k = 0;
        for (int c : m.faceVertexCounts) {
            std::fprintf(stderr, "  f(%d)", c);
            for (int j = 0; j < std::clamp(c, 0, 16) && k < m.faceVertexIndices.size(); ++j)
                std::fprintf(stderr, " %d", m.faceVertexIndices[k++]);
            std::fprintf(stderr, "\n");
        }
    }
    const int kSide = 4;
    RenderSettings rs;
    rs.width = rs.height = kSide;
    rs.samplesPerPixel = 1;
    rs.maxDepth = 4;
    rs.threads = 1;
    rs.seed = flags;
    // Irradiance caches of a few hundred samples at most (their spacing widens): an input is
    // a scene, not a benchmark. At 2000 the caches took 90% of the target's time (51 to 150
    // inputs a second), and a campaign of a million inputs did not fit in two hours.
    rs.dipole.maxSamples = rs.hybrid.cache.maxSamples = 250;
    const Camera camera(cd, kSide, kSide);
    const Renderer renderer(world, camera, rs);
    for (int y = 0; y < kSide; ++y)
        for (int x = 0; x < kSide; ++x) {
            Rng rng = pixelSampleRng(rs.seed, uint32_t(x), uint32_t(y), 0);
            const Ray ray = camera.generateRay(x + 0.5f, y + 0.5f, Vec2(0.5f));
            if (verbose)
                std::fprintf(stderr, "  ray (%g %g %g) -> (%g %g %g) [%g, %g]\n", ray.o.x, ray.o.y,
                             ray.o.z, ray.d.x, ray.d.y, ray.d.z, ray.tMin, ray.tMax);
            FirstHit first;
            RGB albedo(0);
            PathCounters counters;
            const RGB L = renderer.tracer().cameraRadiance(ray, rng, counters, &first, &albedo);
            if (!isFinite(L) || !isFinite(albedo))
                fuzz::fail("non-finite radiance or albedo at pixel (" + std::to_string(x) + ", " +
                           std::to_string(y) + ")");
            if (L.x < 0 || L.y < 0 || L.z < 0)
                fuzz::fail("negative radiance at pixel (" + std::to_string(x) + ", " +
                           std::to_string(y) + ")");
            if (!isFinite(first.aovs.normal)) fuzz::fail("non-finite first-hit normal");
            SurfaceHit hit;
            if (world.intersect(ray, &hit)) {
                checkHit(hit, "camera ray");
                ++hits;
            }
        }
    // Rays from the point light towards the geometry and along a few fixed directions.
    const Vec3 centre = 0.5f * (world.boundsMin() + world.boundsMax());
    const Vec3 dirs[4] = {centre - lightPos, Vec3(0, 0, -1), Vec3(1, 1, 1), -sunDir};
    for (const Vec3& d : dirs) {
        Ray ray;
        ray.o = lightPos;
        ray.d = d;
        if (verbose)
            std::fprintf(stderr, "  light ray (%g %g %g) -> (%g %g %g)\n", ray.o.x, ray.o.y,
                         ray.o.z, ray.d.x, ray.d.y, ray.d.z);
        SurfaceHit hit;
        if (world.intersect(ray, &hit)) {
            checkHit(hit, "light ray");
            ray.tMax = hit.t;
            (void)world.occluded(ray);
        }
    }
    if (verbose) std::fprintf(stderr, "scene: %d of 16 camera rays hit\n", hits);
    fuzz::endInput();
    return 0;
}
