// Mesh primvars that material inputs read (MeshDesc::primvars, USD's UsdPrimvarReader and
// displayColor/displayOpacity, glTF's COLOR_0): carried through validation, both refinement paths
// and triangulation, interpolated at hits, read by the inputs bound to them.
#include "common/log_capture.h"
#include "common/render_helpers.h"
#include "render/primitives.h"
#include "render/surface_shading.h"

using namespace dermis;
using namespace dermis::test;

namespace {

// A primvar that is an affine function of the position: subdivision is affine-invariant, so
// refined and limit values must stay this function of the refined and limit points.
Vec4 affine(const Vec3& p) {
    return Vec4(0.5f + 0.2f * p.x, 0.3f - 0.1f * p.y, 0.4f + 0.3f * p.z, 1);
}

MeshPrimvar affinePrimvar(const MeshDesc& m, int slot) {
    MeshPrimvar pv;
    pv.slot = slot;
    for (const Vec3& p : m.positions)
        pv.values.push_back(affine(p));
    return pv;
}

// The largest difference of a channel's corners from the affine function at their points.
float affineError(const TriMesh& t, const PrimvarChannel& ch) {
    float worst = 0;
    for (size_t c = 0; c < t.indices.size(); ++c) {
        const Vec4 d = ch.corners[c] - affine(t.positions[t.indices[c]]);
        worst = std::max({worst, std::abs(d.x), std::abs(d.y), std::abs(d.z), std::abs(d.w)});
    }
    return worst;
}

MeshDesc triangulated(MeshDesc m) {
    std::vector<int> idx;
    size_t offset = 0;
    for (int n : m.faceVertexCounts) {
        for (int k = 1; k + 1 < n; ++k)
            idx.insert(idx.end(), {m.faceVertexIndices[offset], m.faceVertexIndices[offset + k],
                                   m.faceVertexIndices[offset + k + 1]});
        offset += size_t(n);
    }
    m.faceVertexIndices = idx;
    m.faceVertexCounts.assign(idx.size() / 3, 3);
    return m;
}

} // namespace

TEST(Primvars, RefinementKeepsThemTheSameFunctionOfThePoints) {
    struct Case {
        const char* name;
        MeshDesc mesh;
        SubdivScheme scheme;
    };
    MeshDesc planeNoUv = makePlane(2, 3);
    planeNoUv.uvs.clear(); // the primvars are then the first face-varying channel
    const Case cases[] = {{"plane", makePlane(2, 3), SubdivScheme::CatmullClark},
                          {"plane without uvs", planeNoUv, SubdivScheme::CatmullClark},
                          {"box", makeBox(1, false), SubdivScheme::CatmullClark},
                          {"triangulated box", triangulated(makeBox(1, false)), SubdivScheme::Loop},
                          {"unrefined box", makeBox(1, false), SubdivScheme::None}};
    for (const Case& c : cases)
        for (const RefineMethod method : {RefineMethod::PerFace, RefineMethod::Uniform}) {
            SCOPED_TRACE(std::string(c.name) +
                         (method == RefineMethod::PerFace ? ", per face" : ", uniform"));
            MeshDesc m = c.mesh;
            m.scheme = c.scheme;
            m.refineLevel = c.scheme == SubdivScheme::None ? 0 : 2;
            m.primvars = {affinePrimvar(m, 2)};
            // A constant one, and a per-corner one equal to the affine function too.
            MeshPrimvar constant{5, {Vec4(0.25f, 0.5f, 0.75f, 1)}, false};
            MeshPrimvar corners{7, {}, true};
            for (int v : m.faceVertexIndices)
                corners.values.push_back(affine(m.positions[size_t(v)]));
            // And one of a value per face (face-varying seams on every edge).
            MeshPrimvar perFace{9, {}, true};
            for (size_t f = 0; f < m.faceVertexCounts.size(); ++f)
                perFace.values.insert(perFace.values.end(), size_t(m.faceVertexCounts[f]),
                                      Vec4(float(f), 1, 0, 0));
            m.primvars.push_back(constant);
            m.primvars.push_back(corners);
            m.primvars.push_back(perFace);
            RefineStats stats;
            const TriMesh t = buildTriMesh(m, &stats, nullptr, method);
            EXPECT_EQ(stats.refined, c.scheme != SubdivScheme::None);
            if (c.scheme != SubdivScheme::None) {
                EXPECT_EQ(stats.perFace, method == RefineMethod::PerFace);
            }
            ASSERT_EQ(t.primvars.size(), 4u);
            for (const PrimvarChannel& ch : t.primvars)
                ASSERT_EQ(ch.corners.size(), t.indices.size()) << "slot " << ch.slot;
            EXPECT_EQ(t.primvars[0].slot, 2);
            EXPECT_LT(affineError(t, t.primvars[0]), 2e-4f);
            EXPECT_EQ(t.primvars[1].slot, 5);
            for (const Vec4& v : t.primvars[1].corners)
                EXPECT_NEAR(glm::length(v - constant.values[0]), 0, 1e-5f);
            EXPECT_EQ(t.primvars[2].slot, 7);
            EXPECT_LT(affineError(t, t.primvars[2]), 2e-4f);
            EXPECT_EQ(t.primvars[3].slot, 9);
            for (size_t c = 0; c < t.indices.size(); ++c)
                ASSERT_NEAR(glm::length(t.primvars[3].corners[c] -
                                        Vec4(float(t.sourceFace[c / 3]), 1, 0, 0)),
                            0, 1e-4f)
                    << "corner " << c;
        }
}

TEST(Primvars, InputsReadThemAtTheHitAndTheirValueWhereTheMeshHasNone) {
    SceneDesc s;
    MaterialDesc reads = lambert(RGB(0.9f, 0.1f, 0.1f)); // the value: the readers' fallback
    reads.diffuseColor.primvar = 2;
    reads.specularIntensity.primvar = 3;
    reads.specularIntensity.channel = 1;
    reads.opacity.primvar = 3;
    const int material = addMaterial(s, reads);
    MeshDesc plane = makePlane(2, 2);
    plane.primvars = {affinePrimvar(plane, 2)};
    MeshPrimvar masks{3, {}, false};
    for (const Vec3& p : plane.positions)
        masks.values.push_back(Vec4(0.5f + 0.25f * p.x, 0.1f, 0, 0)); // opacity, specular
    plane.primvars.push_back(masks);
    addMesh(s, plane, Mat4(1), material);
    addMesh(s, makePlane(2, 2), glm::translate(Mat4(1), Vec3(5, 0, 0)), material);
    // glTF's vertex colours tint an untextured colour (kVertexColorSlot).
    MaterialDesc tinted = lambert(RGB(0.5f));
    tinted.tintByVertexColor = true;
    MeshDesc coloured = makePlane(2, 2);
    coloured.primvars = {MeshPrimvar{kVertexColorSlot, {Vec4(1, 0.5f, 0, 0)}, false}};
    addMesh(s, coloured, glm::translate(Mat4(1), Vec3(10, 0, 0)), addMaterial(s, tinted));
    World world;
    std::string err;
    ASSERT_TRUE(world.build(s, WorldOptions(), &err)) << err;

    auto shadeAt = [&](float x, float y, ShadedSurface* out) {
        Ray r;
        r.o = Vec3(x, y, 1);
        r.d = Vec3(0, 0, -1);
        SurfaceHit hit;
        if (!world.intersect(r, &hit)) return false;
        const ShadingContext ctx = makeShadingContext(world, hit, -r.d, 0);
        shadeHit(world, hit, ctx, ShadingMode::Wavelength, NormalMapChoice::Specular, out);
        return true;
    };
    for (const Vec2 xy : {Vec2(-0.7f, -0.2f), Vec2(0.3f, 0.6f), Vec2(0.9f, -0.9f)}) {
        ShadedSurface surf;
        ASSERT_TRUE(shadeAt(xy.x, xy.y, &surf));
        const Vec4 expected = affine(Vec3(xy, 0));
        EXPECT_NEAR(surf.baseColor.x, expected.x, 1e-5f);
        EXPECT_NEAR(surf.baseColor.y, expected.y, 1e-5f);
        EXPECT_NEAR(surf.baseColor.z, expected.z, 1e-5f);
        EXPECT_NEAR(surf.opacity, 0.5f + 0.25f * xy.x, 1e-5f);
        // Without the mesh's primvars: the inputs' values.
        ASSERT_TRUE(shadeAt(xy.x + 5, xy.y, &surf));
        EXPECT_EQ(surf.baseColor, RGB(0.9f, 0.1f, 0.1f));
        EXPECT_EQ(surf.opacity, 1.0f);
        ASSERT_TRUE(shadeAt(xy.x + 10, xy.y, &surf));
        EXPECT_EQ(surf.baseColor, RGB(0.5f, 0.25f, 0));
    }
}

TEST(Primvars, BadOnesAreWarnedAndLeftOutOrZeroed) {
    MeshDesc m = makePlane(2, 1);
    m.name = "/World/Quad";
    m.primvars = {MeshPrimvar{2, {Vec4(1), Vec4(1), Vec4(1)}, false},                   // 3 for 4
                  MeshPrimvar{3, {Vec4(1), Vec4(NAN), Vec4(1), Vec4(INFINITY)}, false}, // NaN
                  MeshPrimvar{3, {Vec4(0.5f)}, false}};                                 // again
    LogCapture log;
    const TriMesh t = buildTriMesh(m);
    ASSERT_EQ(t.primvars.size(), 1u);
    EXPECT_EQ(t.primvars[0].slot, 3);
    for (const Vec4& v : t.primvars[0].corners) {
        EXPECT_TRUE(isFinite(v));
        EXPECT_TRUE(v == Vec4(1) || v == Vec4(0));
    }
    EXPECT_TRUE(log.contains("mesh '/World/Quad': primvar slot 2: its size matches neither"));
    EXPECT_TRUE(log.contains("mesh '/World/Quad': primvar slot 3: NaN/Inf values read as 0"));
    EXPECT_TRUE(log.contains("mesh '/World/Quad': primvar slot 3 is given twice"));
}
