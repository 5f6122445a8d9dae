// Built geometry kept between World builds, for hosts that edit a scene while it renders (the
// Hydra delegate): each mesh's refined triangles and its Embree BVH (a bottom-level scene),
// by the mesh's MeshDesc::cacheSlot. A World built with a cache places every mesh as an
// instance of its BVH, so that
//   - a transform, material or visibility edit (same cacheVersion) reuses the BVH: only the
//     top level, one leaf per instance, is built again;
//   - an edit that leaves the refined triangles' indices as they were (points, normals, uvs)
//     refits the BVH's bounds instead of building it;
//   - anything else builds the mesh again.
// Slots not used by a build are dropped at its end: hidden or removed prims hold no memory.
// Not thread-safe: one World build at a time.
#pragma once

#include "scene.h"
#include "trimesh.h"

#include <embree3/rtcore.h>

#include <memory>
#include <string>
#include <unordered_map>

namespace dermis {

// One refined mesh and, when instanced, its bottom-level BVH (which reads `tri` in place).
struct BuiltMesh {
    TriMesh tri;
    RTCScene scene = nullptr;
    // Whether every edge of the input polygons (positions welded) has two faces or more, for
    // the random walk's warning: refinement and displacement keep it (isClosedSurface).
    bool closed = true;
    BuiltMesh() = default;
    BuiltMesh(const BuiltMesh&) = delete;
    BuiltMesh& operator=(const BuiltMesh&) = delete;
    ~BuiltMesh();
};

// How a build obtained its meshes.
struct GeometryCounts {
    int built = 0, refit = 0, reused = 0;
    double bvhSeconds = 0; // building and refitting the cached BVHs
};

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
    // `displacement`, whose identity desc.cacheVersion must carry).
    std::shared_ptr<const BuiltMesh> acquire(const MeshDesc& desc, GeometryCounts& counts,
                                             const DisplacementFn* displacement = nullptr);

    size_t size() const { return entries_.size(); }

  private:
    struct Entry {
        uint64_t version = 0;
        int refineLevel = 0;
        bool used = false;
        std::shared_ptr<BuiltMesh> mesh;
    };
    RTCDevice device_ = nullptr;
    std::unordered_map<uint64_t, Entry> entries_;
};

} // namespace dermis
