// A render-ready triangle mesh: what subdivision produces and Embree traces.
// Shading attributes are stored per triangle corner, so face-varying data
// (UV seams, hard edges) needs no vertex splitting.
#pragma once

#include "core/math.h"
#include "core/primvar.h"

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace dermis {

struct TriMesh {
    std::vector<Vec3> positions;   // object space, one per vertex
    std::vector<uint32_t> indices; // three per triangle
    std::vector<Vec3> normals;     // per corner (3 per triangle), unit
    std::vector<Vec2> uvs;         // per corner; empty when the mesh has none
    // Per corner; xyz unit, w = handedness (+1 / -1). Empty when no material of the mesh reads
    // them (MeshDesc::needsTangents).
    std::vector<Vec4> tangents;
    std::vector<PrimvarChannel> primvars; // per corner (MeshDesc::primvars)
    std::vector<uint32_t> sourceFace;     // the input face each triangle comes from (elementId)

    size_t triangleCount() const { return indices.size() / 3; }
    size_t bytes() const; // heap memory of the arrays
};

struct MeshDesc;

// How a subdivided mesh is tessellated. PerFace evaluates the limit surface of each base face
// (OpenSubdiv's Bfr) in parallel, holding no refined levels; Uniform refines the whole mesh level
// by level (Far) and takes the last level's limit points. PerFace falls back to Uniform where it
// does not apply (creases or corners, non-manifold topology). Both place the same points;
// PerFace's normals are each face's own.
enum class RefineMethod { PerFace, Uniform };

struct RefineStats {
    int levelUsed = 0;
    bool refined = false;  // OpenSubdiv ran
    bool perFace = false;  // by RefineMethod::PerFace
    bool fellBack = false; // refinement was asked for but the mesh was used unrefined
    bool displaced = false;
    double seconds = 0;
};

// True relief for buildTriMesh: the height along the surface normal at a texture coordinate,
// filtered over `footprint` (both in uv units), in the mesh's object-space units.
using DisplacementFn = std::function<float(Vec2 uv, float footprint)>;

// Validates a mesh description (index ranges, face sizes, non-finite
// positions: bad faces are dropped with one message naming the mesh), welds
// UV-seam duplicates, refines it with OpenSubdiv when a scheme and level > 0
// are given (limit positions and normals, face-varying UVs), triangulates and
// builds tangent frames. Level 0 runs no refinement code.
// With `displacement`, every vertex (welded by position, so that a UV seam stays closed: its
// height is the mean over the vertex's uvs) moves along its normal (the limit normal when
// refined) by the height there, and the normals become the displaced surface's. Without it,
// no displacement code runs.
TriMesh buildTriMesh(const MeshDesc& desc, RefineStats* stats = nullptr,
                     const DisplacementFn* displacement = nullptr,
                     RefineMethod method = RefineMethod::PerFace);

// Whether every edge of the mesh's valid faces, positions welded (UV seams split vertices
// without opening the surface), has two faces or more. Refinement and displacement keep the
// answer, so the input polygons give it cheaply for the refined mesh.
bool isClosedSurface(const MeshDesc& desc);

// The refinement level whose edges are about `targetEdgeLength` (object units): the median
// edge of the mesh halved per level (Loop and Catmull-Clark halve edges), 0 to 8.
int refineLevelForEdgeLength(const MeshDesc& desc, float targetEdgeLength);

// Positions that are bit for bit equal made one (-0 as +0): the distinct ones in first-seen
// order, and for each input position its index among them. Refinement welds UV-seam duplicates
// so; benchmarks of bare OpenSubdiv start from the same topology.
std::vector<Vec3> weldPositions(const std::vector<Vec3>& positions, std::vector<int>* remap);

// Per-corner tangents from UVs (handedness per triangle, so mirrored UVs work),
// orthogonal to the corner normals. Without UVs: an arbitrary frame.
void computeTangents(TriMesh& mesh);

} // namespace dermis
