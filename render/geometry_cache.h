// Built geometry kept between World builds, for hosts that edit a scene while it renders (the
// Hydra delegate): each mesh's refined triangles by the mesh's MeshDesc::cacheSlot, and a
// scene of the meshes placed once, kept between builds too: an Embree dynamic scene (Embree's
// two-level build: a BVH per geometry under one top level), where each is a geometry of its
// own in world space, so that it traces as fast as in a flattened scene. A mesh placed more
// than once is instanced (its bottom-level BVH, built on first need) in the World's own
// scene, which also takes a mesh with a triangle shrunk to a point: Debian's Embree asserts
// in the two-level build where a node's bounds are a point (fuzz/regressions/scene/
// embree-two-level-*), and instances stay out of it for the same reason. So
//   - a transform, material or visibility edit (same cacheVersion) reuses the refined mesh;
//     a moved mesh's world-space vertices are written again and its BVH refitted, the other
//     meshes' BVHs are kept, and the top level over them is built again;
//   - an edit that leaves the refined triangles' indices as they were (points, normals, uvs)
//     refits the BVHs' bounds instead of building them;
//   - anything else builds the mesh again.
// Slots not used by a build are dropped at its end: hidden or removed prims hold no memory.
// While a World still traces the kept scene, the next build makes a new one (its BVHs built
// again). Not thread-safe: one World build at a time.
#pragma once

#include "scene.h"
#include "trimesh.h"

#include <embree3/rtcore.h>

#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace dermis {

// One refined mesh and, when instanced, its bottom-level BVH (which reads `tri` in place).
struct BuiltMesh {
    TriMesh tri;
    RTCScene scene = nullptr;
    // Which build of its slot this is (a cache numbers them; 0: not from a cache).
    uint64_t generation = 0;
    // Whether every edge of the input polygons (positions welded) has two faces or more, for
    // the random walk's warning: refinement and displacement keep it (isClosedSurface). Found
    // only for meshes that need it (a skin material), unknown for the others: on a finely
    // tessellated shape it costs as much as its triangulation.
    std::optional<bool> closed;
    BuiltMesh() = default;
    BuiltMesh(const BuiltMesh&) = delete;
    BuiltMesh& operator=(const BuiltMesh&) = delete;
    ~BuiltMesh();
};

// How a build obtained its meshes.
struct GeometryCounts {
    int built = 0, refit = 0, reused = 0;
    // Meshes placed once, in the kept scene: their geometry made, refitted (moved or new points)
    // or kept as it was.
    int placedBuilt = 0, placedRefit = 0, placedKept = 0;
    double bvhSeconds = 0; // building and refitting the cached BVHs
};

// The largest coordinate Embree handles (its FLT_LARGE): beyond it, ray and vertex components
// are an assertion in Debian's build, undefined results in others (found by fuzz_scene).
inline constexpr float kEmbreeLarge = 1.844e18f;

// An Embree device that reports its errors through the log; null, with `error`, when Embree
// cannot start.
RTCDevice newEmbreeDevice(std::string* error);
// A committed triangle geometry reading `m`'s arrays in place (reserving the tail pad Embree
// needs after the last vertex).
RTCGeometry makeTriangleGeometry(RTCDevice device, TriMesh& m);
// Builds `tri`'s bottom-level BVH on `device`, into `mesh.scene`.
void buildMeshBvh(RTCDevice device, BuiltMesh& mesh);

class GeometryCache {
  public:
    GeometryCache() = default;
    ~GeometryCache();
    GeometryCache(const GeometryCache&) = delete;
    GeometryCache& operator=(const GeometryCache&) = delete;

    // The Embree device every cached BVH lives on (created on first use); null, with `error`,
    // when Embree cannot start.
    RTCDevice device(std::string* error);

    // Marks every slot unused; endBuild() drops those not acquired in between.
    void beginBuild();
    void endBuild();
    // The built mesh for `desc` (whose refine level is final), reused, refitted or built (with
    // `displacement`, whose identity desc.cacheVersion must carry), with its bottom-level BVH
    // when `instanced` and whether it is closed when `needsClosed`.
    std::shared_ptr<const BuiltMesh> acquire(const MeshDesc& desc, GeometryCounts& counts,
                                             const DisplacementFn* displacement = nullptr,
                                             bool instanced = false, bool needsClosed = false);

    // The scene of the meshes placed once: beginKept() before placing, endKept() to commit it.
    // `lease` keeps the World's hold on it, so that the next build knows whether it may change
    // it (else it makes a new one).
    void beginKept();
    // A mesh placed once, by its slot: its triangles transformed by `xf` into world space, as a
    // geometry of the kept scene with ray mask `mask`. Kept from the last build when nothing
    // changed, its vertices written again and its BVH refitted when only the transform or the
    // points did. Returns its geometry id; false (nothing placed: the caller instances it)
    // when a world-space vertex is out of Embree's range or a triangle is shrunk to a point.
    bool placeOnce(uint64_t slot, const BuiltMesh& mesh, const Mat4& xf, uint32_t mask,
                   GeometryCounts& counts, unsigned* geomId);
    // The committed scene (null when no mesh was placed), held through `lease`.
    RTCScene endKept(std::shared_ptr<const void>* lease);
    // Builds the bottom-level BVH of the mesh of `slot` (acquired by this build) if it has none:
    // a mesh placed once that the kept scene does not take is instanced.
    void ensureBvh(uint64_t slot);

    size_t size() const { return entries_.size(); }

  private:
    struct Entry {
        uint64_t version = 0;
        int refineLevel = 0;
        bool used = false;
        std::shared_ptr<BuiltMesh> mesh;
    };
    // A mesh placed once in the kept scene: the geometry (whose buffers Embree owns) and what it
    // was made from.
    struct Placement {
        RTCGeometry geometry = nullptr;
        unsigned geomId = 0;
        uint64_t generation = 0; // of the BuiltMesh it was made from
        size_t vertices = 0, triangles = 0;
        Mat4 xf{1};
        uint32_t mask = ~0u;
        bool used = false;
    };
    void releaseKept();
    RTCDevice device_ = nullptr;
    std::unordered_map<uint64_t, Entry> entries_;
    RTCScene kept_ = nullptr;
    std::shared_ptr<const void> keptLease_; // copies held by the Worlds that trace kept_
    std::unordered_map<uint64_t, Placement> placements_;
    uint64_t generations_ = 0;
};

} // namespace dermis
