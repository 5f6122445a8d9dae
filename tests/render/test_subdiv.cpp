#include "common/render_helpers.h"
#include "core/log.h"
#include "render/trimesh.h"

using namespace dermis;

namespace {
float maxAbsCoordinate(const TriMesh& m) {
    float v = 0;
    for (const Vec3& p : m.positions)
        v = std::max(v, maxComponent(glm::abs(p)));
    return v;
}
} // namespace

TEST(Subdiv, LevelZeroRunsNoRefinement) {
    MeshDesc box = makeBox(1);
    box.scheme = SubdivScheme::CatmullClark;
    box.refineLevel = 0;
    RefineStats st;
    const TriMesh m = buildTriMesh(box, &st);
    EXPECT_FALSE(st.refined);
    EXPECT_EQ(m.triangleCount(), 12u);
    EXPECT_EQ(m.positions.size(), 8u);
}

TEST(Subdiv, CatmullClarkCubeCornerLimitIsKnown) {
    // For the cube [-1,1]^3 the limit of a corner (valence 3) is
    // (9 v + 4 sum(edge neighbours) + sum(face-diagonal neighbours)) / 24 = v / 2.
    MeshDesc box = makeBox(1);
    box.scheme = SubdivScheme::CatmullClark;
    for (int level : {1, 2, 3}) {
        box.refineLevel = level;
        RefineStats st;
        const TriMesh m = buildTriMesh(box, &st);
        ASSERT_TRUE(st.refined);
        EXPECT_EQ(m.triangleCount(), size_t(12) << (2 * level));
        float best = 1e9f;
        for (const Vec3& p : m.positions)
            best = std::min(best, glm::length(p - Vec3(0.5f)));
        EXPECT_LT(best, 1e-5f) << level;
        // Every limit point lies inside the cage and outside the inscribed corner-limit box.
        EXPECT_LE(maxAbsCoordinate(m), 1.0f);
        for (const Vec3& n : m.normals)
            EXPECT_NEAR(glm::length(n), 1.0f, 1e-4f);
    }
}

TEST(Subdiv, InfinitelySharpCreasesKeepTheCage) {
    MeshDesc box = makeBox(1);
    box.scheme = SubdivScheme::CatmullClark;
    box.refineLevel = 2;
    const int edges[12][2] = {{0, 1}, {2, 3}, {4, 5}, {6, 7}, {0, 2}, {1, 3},
                              {4, 6}, {5, 7}, {0, 4}, {1, 5}, {2, 6}, {3, 7}};
    for (const auto& e : edges) {
        box.creaseIndices.insert(box.creaseIndices.end(), {e[0], e[1]});
        box.creaseSharpness.push_back(10);
    }
    const TriMesh m = buildTriMesh(box);
    float best = 1e9f;
    for (const Vec3& p : m.positions)
        best = std::min(best, glm::length(p - Vec3(1)));
    EXPECT_LT(best, 1e-4f); // the corner stays where it was
}

TEST(Subdiv, FaceVaryingUvsAreContinuousAcrossFaces) {
    MeshDesc plane = makePlane(2, 3);
    plane.scheme = SubdivScheme::CatmullClark;
    plane.refineLevel = 2;
    const TriMesh m = buildTriMesh(plane);
    ASSERT_EQ(m.uvs.size(), m.indices.size());
    std::vector<Vec2> uvOfVertex(m.positions.size(), Vec2(NAN));
    for (size_t c = 0; c < m.indices.size(); ++c) {
        Vec2& u = uvOfVertex[m.indices[c]];
        if (std::isnan(u.x))
            u = m.uvs[c];
        else
            EXPECT_LT(glm::length(u - m.uvs[c]), 1e-5f);
    }
}

TEST(Subdiv, LoopForTrianglesAndWeldedSeams) {
    MeshDesc sphere = makeSphere(1, 16, 8); // has a UV seam of duplicated positions
    sphere.scheme = SubdivScheme::Loop;
    sphere.refineLevel = 2;
    RefineStats st;
    const TriMesh m = buildTriMesh(sphere, &st);
    ASSERT_TRUE(st.refined);
    // Welded: the refined surface is closed, so every edge is shared by exactly two triangles.
    std::map<std::pair<uint32_t, uint32_t>, int> edgeUse;
    for (size_t t = 0; t < m.triangleCount(); ++t)
        for (int k = 0; k < 3; ++k) {
            uint32_t a = m.indices[3 * t + k], b = m.indices[3 * t + (k + 1) % 3];
            edgeUse[{std::min(a, b), std::max(a, b)}]++;
        }
    int boundary = 0;
    for (const auto& [e, n] : edgeUse)
        boundary += n != 2;
    EXPECT_EQ(boundary, 0);
    for (const Vec3& p : m.positions)
        EXPECT_NEAR(glm::length(p), 1.0f, 0.12f);
}

TEST(Subdiv, HolesRemoveFaces) {
    MeshDesc plane = makePlane(2, 2);
    plane.scheme = SubdivScheme::CatmullClark;
    plane.refineLevel = 1;
    const size_t full = buildTriMesh(plane).triangleCount();
    plane.holeFaces = {0};
    EXPECT_EQ(buildTriMesh(plane).triangleCount(), full * 3 / 4);
}

TEST(Subdiv, TangentsFollowUvsAndMirroredUvsFlipHandedness) {
    MeshDesc plane = makePlane(2, 1);
    TriMesh m = buildTriMesh(plane);
    for (const Vec4& t : m.tangents) {
        EXPECT_NEAR(t.x, 1.0f, 1e-5f);
        EXPECT_EQ(t.w, 1.0f);
    }
    for (Vec2& uv : plane.uvs)
        uv.x = 1 - uv.x; // mirrored in u
    m = buildTriMesh(plane);
    for (const Vec4& t : m.tangents) {
        EXPECT_NEAR(t.x, -1.0f, 1e-5f);
        EXPECT_EQ(t.w, -1.0f);
    }
}

TEST(Subdiv, BadTopologyIsDroppedOrRenderedUnrefined) {
    MeshDesc m = makeBox(1);
    m.faceVertexIndices[0] = 99;     // out of range
    m.positions[5] = Vec3(NAN);      // poisons the faces that use it
    m.faceVertexCounts.push_back(2); // degenerate face
    m.faceVertexIndices.insert(m.faceVertexIndices.end(), {0, 1});
    m.scheme = SubdivScheme::CatmullClark;
    m.refineLevel = 2;
    const TriMesh t = buildTriMesh(m);
    for (const Vec3& p : t.positions)
        EXPECT_TRUE(isFinite(p));
    EXPECT_GT(t.triangleCount(), 0u);
    for (uint32_t i : t.indices)
        EXPECT_LT(i, t.positions.size());
    for (const Vec3& n : t.normals)
        EXPECT_TRUE(isFinite(n));
    // Non-manifold (an edge shared by three faces) with refinement: no crash, something renders.
    MeshDesc nm;
    nm.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
    nm.faceVertexCounts = {3, 3, 3};
    nm.faceVertexIndices = {0, 1, 2, 1, 0, 3, 0, 1, 4};
    nm.scheme = SubdivScheme::Loop;
    nm.refineLevel = 2;
    const TriMesh n = buildTriMesh(nm);
    EXPECT_GT(n.triangleCount(), 0u);
    for (const Vec3& p : n.positions)
        EXPECT_TRUE(isFinite(p));
}

TEST(Subdiv, NastyTopologiesRefineOrFallBackCleanly) {
    // Repeated vertices in a face, a bow-tie vertex, opposite windings on a shared edge,
    // and a face using one vertex three times: each either refines or is rendered unrefined.
    std::vector<MeshDesc> cases;
    MeshDesc repeated;
    repeated.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
    repeated.faceVertexCounts = {4, 3};
    repeated.faceVertexIndices = {0, 1, 1, 2, 0, 2, 3};
    cases.push_back(repeated);
    MeshDesc bowtie;
    bowtie.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
    bowtie.faceVertexCounts = {3, 3};
    bowtie.faceVertexIndices = {0, 1, 2, 0, 3, 4};
    cases.push_back(bowtie);
    MeshDesc flipped;
    flipped.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
    flipped.faceVertexCounts = {3, 3};
    flipped.faceVertexIndices = {0, 1, 2, 1, 2, 3};
    cases.push_back(flipped);
    MeshDesc same;
    same.positions = {{0, 0, 0}, {1, 0, 0}};
    same.faceVertexCounts = {3};
    same.faceVertexIndices = {0, 0, 0};
    cases.push_back(same);
    for (SubdivScheme scheme : {SubdivScheme::CatmullClark, SubdivScheme::Loop})
        for (MeshDesc m : cases) {
            m.scheme = scheme;
            m.refineLevel = 2;
            RefineStats st;
            const TriMesh t = buildTriMesh(m, &st);
            EXPECT_TRUE(st.refined || st.fellBack || t.triangleCount() == 0);
            for (const Vec3& p : t.positions)
                EXPECT_TRUE(isFinite(p));
            for (const Vec3& n : t.normals)
                EXPECT_TRUE(isFinite(n));
            for (uint32_t i : t.indices)
                EXPECT_LT(i, t.positions.size());
        }
}

TEST(Subdiv, OpenSubdivWarningsGoToTheLogNotStdout) {
    // A crease on an edge the mesh does not have (0-7 is a diagonal of the cube).
    MeshDesc box = makeBox(1);
    box.scheme = SubdivScheme::CatmullClark;
    box.refineLevel = 1;
    box.creaseIndices = {0, 7};
    box.creaseSharpness = {2};
    std::vector<std::string> messages;
    resetLogOnce(); // an earlier test in this process may have reported the same message
    setLogSink([&](LogLevel, const std::string& m) { messages.push_back(m); });
    testing::internal::CaptureStdout();
    const TriMesh m = buildTriMesh(box);
    const std::string out = testing::internal::GetCapturedStdout();
    setLogSink(nullptr);
    EXPECT_GT(m.triangleCount(), 12u); // refined all the same
    EXPECT_EQ(out, "") << "OpenSubdiv printed to stdout";
    bool found = false;
    for (const std::string& msg : messages)
        found = found || msg.find("OpenSubdiv: ") != std::string::npos;
    EXPECT_TRUE(found) << "no OpenSubdiv message in the log";
}
