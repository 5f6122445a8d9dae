// Texture-space baking of a mesh: per texel of its UV atlas, the surface's
// normal, position, tangent frame, mean curvature and chart id. These are what
// `fuse` (mesh normals, charts), `synthesize` (charts, texel size) and tangent
// conversion need. Triangles are rasterised in UV space (texel centres, the
// glTF convention: uv (0,0) is the image's top-left corner); texels outside
// every triangle within `padding` texels of a chart take their nearest chart
// texel's values (so that filtering across chart borders sees no holes), and
// keep chart id -1.
#pragma once

#include "core/image.h"
#include "normalmap.h"
#include "progress.h"
#include "render/trimesh.h"

#include <string>
#include <vector>

namespace dermis {

struct BakeParams {
    int width = 1024, height = 1024;
    int padding = 4; // texels
};

struct BakeResult {
    Image normal;    // unit, in the mesh's (world) space; (0,0,1) outside charts
    Image position;  // world space
    Image tangent;   // xyz unit tangent, w handedness (+1 / -1)
    Image curvature; // mean curvature H (1 / scene unit; a sphere of radius r: 1 / r)
    ChartMap charts;
    double coverage = 0;        // fraction of texels inside a chart
    double overlapFraction = 0; // of chart texels covered by more than one triangle
    double texelWorldSize = 0;  // median world-space size of one texel (scene units)
    int chartCount = 0;
    double projectedFraction = -1; // of chart texels, after projectFromSource (-1: not run)
};

// One mesh (already placed in world space) with per-corner uvs. Errors: no
// uvs, no usable triangle, absurd sizes; one line each in `errors`.
bool bakeMesh(const TriMesh& mesh, const BakeParams& params, BakeResult& out,
              std::vector<std::string>& errors, const ProgressFn& progress = {});

// Replaces the bake's normals and positions with those of another mesh (a finer scan of the
// same surface, already placed in the same space), traced with Embree: from each chart texel,
// a ray from `maxDistance` outside along the baked normal, back through the surface, takes the
// first point of `source` within `maxDistance` of it (a cage of that depth). Texels whose ray
// finds nothing keep their own values; projectedFraction is the share that found it. Errors: a
// source with no triangle, a distance that is not positive.
bool projectFromSource(const TriMesh& source, float maxDistance, BakeResult& bake,
                       std::vector<std::string>& errors, const ProgressFn& progress = {});

} // namespace dermis
