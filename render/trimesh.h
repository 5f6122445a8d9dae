// A render-ready triangle mesh: what subdivision produces and Embree traces.
// Shading attributes are stored per triangle corner, so face-varying data
// (UV seams, hard edges) needs no vertex splitting.
#pragma once

#include "core/math.h"

#include <cstdint>
#include <string>
#include <vector>

namespace dermis {

struct TriMesh {
    std::vector<Vec3> positions;      // object space, one per vertex
    std::vector<uint32_t> indices;    // three per triangle
    std::vector<Vec3> normals;        // per corner (3 per triangle), unit
    std::vector<Vec2> uvs;            // per corner; empty when the mesh has none
    std::vector<Vec4> tangents;       // per corner; xyz unit, w = handedness (+1 / -1)
    std::vector<RGB> colors;          // per corner; empty when none
    std::vector<uint32_t> sourceFace; // the input face each triangle comes from (elementId)

    size_t triangleCount() const { return indices.size() / 3; }
};

struct MeshDesc;

struct RefineStats {
    int levelUsed = 0;
    bool refined = false;  // OpenSubdiv ran
    bool fellBack = false; // refinement was asked for but the mesh was used unrefined
    double seconds = 0;
};

// Validates a mesh description (index ranges, face sizes, non-finite
// positions: bad faces are dropped with one message naming the mesh), welds
// UV-seam duplicates, refines it with OpenSubdiv when a scheme and level > 0
// are given (limit positions and normals, face-varying UVs), triangulates and
// builds tangent frames. Level 0 runs no refinement code.
TriMesh buildTriMesh(const MeshDesc& desc, RefineStats* stats = nullptr);

// Per-corner tangents from UVs (handedness per triangle, so mirrored UVs work),
// orthogonal to the corner normals. Without UVs: an arbitrary frame.
void computeTangents(TriMesh& mesh);

} // namespace dermis
