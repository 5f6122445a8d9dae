#include "common/render_helpers.h"
#include "core/log.h"
#include "render/trimesh.h"

#include <algorithm>
#include <map>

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

namespace {
// For each vertex of `a`, the nearest vertex of `b` (brute force: test meshes are small) and the
// largest of those distances.
std::vector<uint32_t> nearestVertices(const TriMesh& a, const TriMesh& b, float* worst) {
    std::vector<uint32_t> nearest(a.positions.size());
    *worst = 0;
    for (size_t i = 0; i < a.positions.size(); ++i) {
        float best = 1e30f;
        for (size_t j = 0; j < b.positions.size(); ++j) {
            const float d = glm::length(a.positions[i] - b.positions[j]);
            if (d < best) {
                best = d;
                nearest[i] = uint32_t(j);
            }
        }
        *worst = std::max(*worst, best);
    }
    return nearest;
}

// Every undirected edge of the triangles has exactly two triangles: the tessellation of a closed
// surface shares the points on its base edges and vertices.
bool everyEdgeHasTwoTriangles(const TriMesh& m) {
    std::map<std::pair<uint32_t, uint32_t>, int> uses;
    for (size_t t = 0; t < m.triangleCount(); ++t)
        for (int k = 0; k < 3; ++k) {
            const uint32_t a = m.indices[3 * t + k], b = m.indices[3 * t + (k + 1) % 3];
            ++uses[{std::min(a, b), std::max(a, b)}];
        }
    return std::all_of(uses.begin(), uses.end(), [](const auto& e) { return e.second == 2; });
}
} // namespace

TEST(Subdiv, PerFaceTessellationPlacesUniformRefinementsPointsWithoutCracks) {
    struct Case {
        std::string name;
        MeshDesc mesh;
        float tolerance; // of positions, relative to the mesh's size
        bool smooth = true;
    };
    std::vector<Case> cases;
    MeshDesc box = makeBox(1);
    box.scheme = SubdivScheme::CatmullClark;
    cases.push_back({"catmull-clark box", box, 1e-5f});
    // Quads and the poles' triangles (n-gons to Catmull-Clark), with face-varying uvs.
    MeshDesc sphere = makeSphere(1, 12, 6);
    sphere.scheme = SubdivScheme::CatmullClark;
    cases.push_back({"catmull-clark sphere", sphere, 1e-3f});
    // Loop needs triangles: the sphere's faces fanned.
    MeshDesc tris = sphere;
    tris.faceVertexCounts.clear();
    tris.faceVertexIndices.clear();
    size_t offset = 0;
    for (int n : sphere.faceVertexCounts) {
        for (int k = 1; k + 1 < n; ++k) {
            for (int c : {0, k, k + 1})
                tris.faceVertexIndices.push_back(sphere.faceVertexIndices[offset + c]);
            tris.faceVertexCounts.push_back(3);
        }
        offset += size_t(n);
    }
    tris.uvs.clear();
    tris.normals.clear();
    tris.scheme = SubdivScheme::Loop;
    cases.push_back({"loop sphere", tris, 1e-3f});
    MeshDesc bilinear = box;
    bilinear.scheme = SubdivScheme::Bilinear;
    cases.push_back({"bilinear box", bilinear, 1e-6f, false});
    for (const Case& c : cases)
        for (int level : {1, 2, 3}) {
            SCOPED_TRACE(c.name + " level " + std::to_string(level));
            MeshDesc m = c.mesh;
            m.refineLevel = level;
            RefineStats perFaceStats, uniformStats;
            const TriMesh perFace = buildTriMesh(m, &perFaceStats, nullptr, RefineMethod::PerFace);
            const TriMesh uniform = buildTriMesh(m, &uniformStats, nullptr, RefineMethod::Uniform);
            ASSERT_TRUE(perFaceStats.perFace);
            ASSERT_FALSE(uniformStats.perFace);
            ASSERT_EQ(perFace.triangleCount(), uniform.triangleCount());
            ASSERT_EQ(perFace.positions.size(), uniform.positions.size());
            EXPECT_TRUE(everyEdgeHasTwoTriangles(perFace));
            float worst = 0;
            const std::vector<uint32_t> nearest = nearestVertices(perFace, uniform, &worst);
            EXPECT_LT(worst, c.tolerance);
            // Each corner's normal is its face's limit normal there: uniform refinement's at the
            // same point (the surfaces are smooth), and on the triangle's front side.
            float worstDegrees = 0, worstFront = 1;
            size_t tangentCorners = 0, tangentsAgreeing = 0;
            for (size_t t = 0; t < perFace.triangleCount(); ++t) {
                const uint32_t* i = &perFace.indices[3 * t];
                const Vec3 ng =
                    glm::normalize(glm::cross(perFace.positions[i[1]] - perFace.positions[i[0]],
                                              perFace.positions[i[2]] - perFace.positions[i[0]]));
                for (int k = 0; k < 3; ++k) {
                    const Vec3& n = perFace.normals[3 * t + k];
                    worstFront = std::min(worstFront, glm::dot(n, ng));
                    // The uniform mesh's normal at the matching vertex (any of its corners).
                    for (size_t u = 0; u < uniform.indices.size(); ++u)
                        if (uniform.indices[u] == nearest[i[k]]) {
                            worstDegrees =
                                std::max(worstDegrees,
                                         glm::degrees(safeAcos(glm::dot(n, uniform.normals[u]))));
                            // Tangents along the texture's u, from the derivatives here and
                            // from the triangles' uvs there: the same direction and handedness.
                            const Vec4& a = perFace.tangents[3 * t + k];
                            const Vec4& b = uniform.tangents[u];
                            ASSERT_NEAR(glm::length(Vec3(a)), 1.0f, 1e-3f);
                            ASSERT_LT(std::abs(glm::dot(Vec3(a), n)), 1e-3f);
                            ++tangentCorners;
                            tangentsAgreeing += a.w == b.w && glm::dot(Vec3(a), Vec3(b)) > 0.99f;
                            break;
                        }
                }
            }
            if (c.smooth) {
                EXPECT_LT(worstDegrees, 1.0f);
            }
            EXPECT_GT(worstFront, 0.5f);
            // The triangles' estimate converges to the derivative as the triangles shrink.
            if (!m.uvs.empty() && level == 3) {
                EXPECT_EQ(tangentCorners, perFace.indices.size());
                EXPECT_GT(double(tangentsAgreeing), 0.95 * double(tangentCorners));
            }
            // Each triangle keeps its base face (the elementId AOV).
            std::vector<size_t> perFaceCount(m.faceVertexCounts.size()),
                uniformCount(m.faceVertexCounts.size());
            for (uint32_t f : perFace.sourceFace)
                ++perFaceCount.at(f);
            for (uint32_t f : uniform.sourceFace)
                ++uniformCount.at(f);
            EXPECT_EQ(perFaceCount, uniformCount);
        }
}

TEST(Subdiv, PerFaceTessellationLeavesNonManifoldMeshesToUniformRefinement) {
    MeshDesc fin; // three quads on one edge
    fin.positions = {{0, 0, 0},  {0, 0, 1},  {1, 0, 0}, {1, 0, 1},
                     {-1, 0, 0}, {-1, 0, 1}, {0, 1, 0}, {0, 1, 1}};
    fin.faceVertexCounts = {4, 4, 4};
    fin.faceVertexIndices = {0, 2, 3, 1, 0, 1, 5, 4, 0, 6, 7, 1};
    fin.scheme = SubdivScheme::CatmullClark;
    fin.refineLevel = 2;
    RefineStats st;
    const TriMesh m = buildTriMesh(fin, &st);
    EXPECT_TRUE(st.refined);
    EXPECT_FALSE(st.perFace);
    EXPECT_EQ(m.triangleCount(), 3u * 32u);
}

TEST(Subdiv, PerFaceTangentsFollowTheTexturesU) {
    // A plane with uvs u = x, v = y (scaled), and its mirror u = -x: the tangent along u is +x
    // (handedness +1) and -x (handedness -1) at every corner, at every level.
    for (float mirror : {1.0f, -1.0f})
        for (int level : {1, 3}) {
            MeshDesc plane = makePlane(2, 3);
            for (size_t i = 0; i < plane.uvs.size(); ++i)
                plane.uvs[i] =
                    Vec2(mirror * plane.positions[i].x * 0.3f, plane.positions[i].y * 0.3f);
            plane.scheme = SubdivScheme::CatmullClark;
            plane.refineLevel = level;
            RefineStats st;
            const TriMesh m = buildTriMesh(plane, &st);
            ASSERT_TRUE(st.perFace);
            ASSERT_EQ(m.tangents.size(), m.indices.size());
            for (const Vec4& t : m.tangents) {
                EXPECT_NEAR(t.x, mirror, 1e-4f);
                EXPECT_EQ(t.w, mirror);
            }
        }
}
