// Procedural meshes (UV sphere, plane, box), used by tests, benchmarks and the
// procedural demo, and for implicit shapes from front ends.
#pragma once

#include "scene.h"

namespace dermis {

// UV sphere of `radius` centred at the origin, with per-vertex normals and uvs.
MeshDesc makeSphere(float radius, int segments = 64, int rings = 32);
// Square in the xy plane, facing +z, side `size`, subdivided `n` x `n` quads, uv in [0,1].
MeshDesc makePlane(float size, int n = 1);
// Axis-aligned box [-h, h]^3 as 6 quads (8 shared vertices), outward faces; with `flatNormals`,
// face-varying normals of its faces (a slab of medium that is flat up to its edges), else none
// (smooth vertex normals are derived).
MeshDesc makeBox(float halfSize, bool flatNormals = false);

// A closed surface of revolution about +z, as UsdGeom's implicit shapes are (before their
// `axis` turns +z): a sphere of `radiusBottom`; a cylinder from radiusBottom at z = -height/2
// to radiusTop at +height/2, with flat caps (a cone is radiusTop 0); a capsule, spherical caps
// tangent to such a cylinder (UsdGeomCapsule_1's construction, which Storm's tessellation
// follows). Exact normals (crease-split at the caps' rims) and uvs (u around the axis, v along
// the profile from bottom to top); outward, counter-clockwise faces.
struct RevolvedShape {
    enum class Kind { Sphere, Cylinder, Capsule };
    Kind kind = Kind::Sphere;
    float radiusBottom = 1, radiusTop = 1, height = 2;
};
// Tessellated so that no point of the triangles is further than `chordError` x the largest
// radius of its circles and arcs from the surface: their segments have sagittas of half
// that, so that a quad's diagonal, which has both, stays within it too. A silhouette is round to
// that fraction of its size. Not positive or not finite: 1e-4. At most `maxSegments` segments
// around the axis.
MeshDesc makeRevolvedShape(const RevolvedShape& shape, float chordError, int maxSegments = 4096);
// The same with `segments` segments around the axis (a multiple of 4, at least 8) and arcs in
// steps of the same angle: revolvedShapeSegments(chordError, maxSegments) gives the above.
MeshDesc makeRevolvedShape(const RevolvedShape& shape, int segments);
int revolvedShapeSegments(float chordError, int maxSegments = 4096);
// The number of segments of a full circle whose sagitta is `chordError` x its radius.
int circleSegmentsForChordError(float chordError, int maxSegments);

} // namespace dermis
