// Built geometry kept between World builds, for hosts that edit a scene while it renders (the
// Hydra delegate): each mesh's refined triangles by the mesh's MeshDesc::cacheSlot, and a top
// level that keeps its geometries' BVHs from one build to the next. In a World built with a
// cache
//   - a mesh placed once is traced from a world-space copy of its points in that top level, as
//     fast as in a World without a cache; a transform edit moves the copy and refits its BVH;
//   - a mesh placed more often is an instance of its own object-space BVH (a bottom-level
//     scene), which a transform edit reuses;
//   - an edit that leaves the refined triangles' indices as they were (points, normals, uvs)
//     refits the BVHs instead of building them; anything else builds the mesh again;
//   - a material or visibility edit reuses everything.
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
    // Meshes placed once whose world-space copy in the cache's top level was moved to a new
    // transform and its BVH refitted (a transform edit; reused counts them too).
    int moved = 0;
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
// A committed triangle geometry reading `positions` (with the tail pad reserved) and `indices`
// in place.
RTCGeometry makeTriangleGeometry(RTCDevice device, std::vector<Vec3>& positions,
                                 const std::vector<uint32_t>& indices);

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
    // `displacement`, whose identity desc.cacheVersion must carry). Its object-space BVH is
    // built only for `instanced` use: a mesh traced from a world-space copy needs none.
    std::shared_ptr<const BuiltMesh> acquire(const MeshDesc& desc, GeometryCounts& counts,
                                             const DisplacementFn* displacement = nullptr,
                                             bool instanced = true);

    // The top level that a World built with this cache traces: a dynamic Embree scene, whose
    // geometries keep their BVHs from one build to the next. A mesh placed once is in it as a
    // world-space copy of its points, traced as fast as the meshes of a World without a cache
    // (no instance transform); a transform edit moves the copy and refits its BVH, and builds
    // no BVH. What else a build attaches (instances of meshes placed more than once, meshes
    // without a cache slot) is detached when the next build begins.
    // One World holds the top level at a time: beginTopLevel() is null while another does (that
    // World then builds a top level of its own, of instances).
    RTCScene beginTopLevel();
    struct Flattened {
        unsigned geomId = RTC_INVALID_GEOMETRY_ID;
        const std::vector<Vec3>* positions = nullptr; // world space, as traced
    };
    // `slot`'s mesh at `transform` in the top level being built: kept, moved (refitted) or
    // attached. The mesh must have triangles.
    Flattened placeFlattened(uint64_t slot, const std::shared_ptr<const BuiltMesh>& mesh,
                             const Mat4& transform, GeometryCounts& counts);
    unsigned attachForThisBuild(RTCGeometry geometry); // detached when the next build begins
    void commitTopLevel();  // drops the copies this build did not place, then commits
    void releaseTopLevel(); // by the World that held it, when it is destroyed

    size_t size() const { return entries_.size(); }

  private:
    struct Entry {
        uint64_t version = 0;
        int refineLevel = 0;
        bool used = false;
        std::shared_ptr<BuiltMesh> mesh;
    };
    struct FlatEntry {
        std::shared_ptr<const BuiltMesh> mesh; // whose indices Embree reads
        Mat4 transform{1};
        std::vector<Vec3> positions; // the world-space copy Embree reads
        unsigned geomId = RTC_INVALID_GEOMETRY_ID;
        bool used = false;
    };
    RTCDevice device_ = nullptr;
    std::unordered_map<uint64_t, Entry> entries_;
    RTCScene top_ = nullptr;
    bool topLent_ = false;
    std::unordered_map<uint64_t, FlatEntry> flat_;
    std::vector<unsigned> transient_; // geomIDs attached for one build only
};

} // namespace dermis
