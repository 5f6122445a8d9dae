// The built, traceable scene: refined meshes, the Embree BVH, materials with
// their textures, and lights. Built once from a SceneDesc; read-only while
// rendering (several threads trace it at once).
#pragma once

#include "geometry_cache.h"
#include "lights.h"
#include "scene.h"
#include "trimesh.h"

#include <embree3/rtcore.h>

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace dermis {

struct Ray {
    Vec3 o, d;
    float tMin = 0, tMax = kInfinity;
    uint32_t mask = ~0u; // Embree's ray mask: a light's shadow rays see only its shadow group
};

// What a ray hit, with everything shading needs and the error bound of p.
struct SurfaceHit {
    float t = kInfinity;
    Vec3 p, pError;
    Vec3 ng; // geometric normal (world), not flipped
    Vec3 ns; // interpolated shading normal (world), unit
    Vec4 tangent{1, 0, 0, 1};
    Vec2 uv{0};
    bool hasUv = false;
    float b1 = 0, b2 = 0; // barycentrics in the triangle (for its primvars)
    float uvPerWorld = 0; // sqrt(uv area / world area) of the triangle, for texture footprints
    int instance = -1;
    uint32_t triangle = 0;
    uint32_t face = 0; // the input (authored) face the triangle comes from: elementId
    int material = -1;
};

// How one refined or displaced mesh was built.
struct MeshRefinement {
    std::string name;
    int level = 0;
    bool displaced = false;
    float edgeLength = 0; // the target it was refined to (object units), 0: an explicit level
    size_t triangles = 0, bytes = 0;
    double seconds = 0;
};

struct WorldStats {
    size_t inputTriangles = 0, outputTriangles = 0;
    std::vector<MeshRefinement> refinements; // meshes refined or displaced by this build
    // Reading and packing textures and preparing materials; refining meshes; building BVHs.
    double textureSeconds = 0, refineSeconds = 0, bvhSeconds = 0;
    int meshes = 0, instances = 0, embreeInstances = 0, lights = 0;
    GeometryCounts geometry;     // meshes built, refitted and reused (from a GeometryCache)
    size_t texturesReleased = 0; // shared store: entries this build no longer needed
    size_t textureBytes = 0;     // in-memory packed normal sets of the store
    // The in-memory normal set of each material that has one (the rest of a material's
    // textures are in OpenImageIO's bounded cache).
    struct MaterialMemory {
        std::string material;
        size_t normalSetBytes = 0;
    };
    std::vector<MaterialMemory> materialMemory;
};

struct WorldOptions {
    int refineLevelOverride = -1; // >= 0 replaces every mesh's level
    // A target edge length for meshes that are refined (they have a subdivision scheme) or
    // displaced: each gets the level whose edges come closest (refineLevelForEdgeLength).
    // With edgeLengthInMm, millimetres through the mesh's material's unitsPerMm. 0: the
    // meshes' own levels; a displaced mesh without one is refined to one texel of its map.
    float targetEdgeLength = 0;
    bool edgeLengthInMm = false;
    // Refinement beyond this many triangles per mesh is lowered a level at a time (warned).
    size_t maxTrianglesPerMesh = size_t(1) << 26;
    // Keeps built meshes between builds (see geometry_cache.h); every mesh with a cacheSlot is
    // then placed as an instance. Must outlive the World.
    GeometryCache* cache = nullptr;
    // Textures kept between builds (files read again only when they change); null: this
    // World's own. No other World may read a shared store while this one builds: what this
    // scene does not use is released (TextureStore::endBuild).
    std::shared_ptr<TextureStore> textures;
};

// How a World refines and displaces a mesh placed with `material` (object space scaled by
// `objectScale`): the final description (scheme and level, from the options, the mesh's own
// level or its displacement map's resolution) and the displacement, reading `store`. Exposed so
// that tools (the truth asset's bake) build exactly the geometry a render traces.
struct MeshPlan {
    MeshDesc desc;
    DisplacementFn displacement; // empty: not displaced
    float edgeLength = 0;        // the target the level came from (object units); 0: explicit
};
MeshPlan planMesh(const MeshDesc& mesh, const MaterialDesc& material, float objectScale,
                  const WorldOptions& options, const TextureStore& store,
                  const std::vector<TextureHandle>& textureHandles);

class World {
  public:
    World();
    ~World();
    World(const World&) = delete;
    World& operator=(const World&) = delete;

    // Builds everything. Bad meshes, transforms and lights are dropped or fixed
    // with a message; this only fails (returns false, with `error`) when Embree
    // itself cannot start.
    bool build(const SceneDesc& scene, const WorldOptions& options, std::string* error);

    // Closest hit; false on a miss or an invalid ray (NaN/Inf, zero direction),
    // which is reported once per `sourceTag` and never reaches Embree.
    bool intersect(const Ray& ray, SurfaceHit* hit, uint64_t sourceTag = ~0ull) const;
    bool occluded(const Ray& ray, uint64_t sourceTag = ~0ull) const;
    // Closest hits of coherent rays (the samples of one pixel, a tile's camera rays), through
    // Embree's 8-wide packets: found[i] and hits[i] as intersect(rays[i]) gives them.
    void intersectCoherent(const Ray* rays, int count, SurfaceHit* hits, bool* found,
                           uint64_t sourceTag = ~0ull) const;
    // occluded() of each of a batch of rays (the shadow rays of a pixel's first hits), through
    // Embree's 8-wide packets.
    // `sourceTags`, when given, names each ray's source for the invalid-ray report.
    void occludedCoherent(const Ray* rays, int count, bool* occluded,
                          const uint64_t* sourceTags = nullptr) const;

    // Instances (placements of meshes) and their triangles, for passes over the
    // surface (the dipole's irradiance samples).
    int instanceCount() const { return int(instances_.size()); }
    // The materials an instance's faces use, the most used (by triangles) first; the first is
    // the instance's own when no face has another.
    const std::vector<int>& instanceMaterials(int instance) const {
        return instances_[instance].materials;
    }
    // The material of one of an instance's triangles (its face's, else the instance's).
    int triangleMaterial(int instance, uint32_t triangle) const;
    size_t triangleCount(int instance) const;
    float triangleArea(int instance, uint32_t triangle) const; // world space
    // The point at barycentrics (b1, b2) of a triangle, filled in as a hit
    // there would be (t = 0).
    void surfacePoint(int instance, uint32_t triangle, float b1, float b2, SurfaceHit* out) const;

    // The scene's materials by index; any other index (-1 among them) is the fallback.
    const MaterialDesc& material(int index) const;
    int materialCount() const { return int(materials_.size()); }
    const MaterialRuntime* materialRuntime(int index) const {
        return index >= 0 && size_t(index) < runtimes_.size() ? &runtimes_[index] : nullptr;
    }
    const TextureStore& textures() const { return *textures_; }
    const std::vector<TextureHandle>& textureHandles() const { return textureHandles_; }
    const LightSet& lights() const { return lights_; }
    const InstanceDesc& instance(int i) const { return instances_[i].desc; }
    const Mat3& normalMatrix(int instance) const { return instances_[instance].normalXf; }
    // The hit triangle's primvars at the hit point (none for a miss).
    PrimvarPoint primvarsAt(const SurfaceHit& hit) const;
    const WorldStats& stats() const { return stats_; }
    // Meshes with a skin material that are not closed (some edge, after welding
    // by position, has only one face): a random walk inside them can leak out.
    // Names, for a warning. Computed on demand.
    std::vector<std::string> openSkinMeshes() const;
    // Axis-aligned bounds of all geometry (world space).
    Vec3 boundsMin() const { return bmin_; }
    Vec3 boundsMax() const { return bmax_; }
    // The Embree scenes holding the World's geometry (the kept scene of a cache, its own): a ray
    // meets the nearest hit of both.
    std::vector<RTCScene> embreeScenes() const;
    RTCDevice embreeDevice() const { return device_; }

  private:
    struct Instance {
        InstanceDesc desc;
        int mesh = -1;
        bool worldSpace = false; // mesh transformed into world space in the top scene
        Mat4 xf{1};
        Mat3 normalXf{1};
        // |det| of xf: an object-space cross product taken through normalXf has the world
        // direction but its area divided by this.
        float areaScale = 1;
        int material = -1;          // of faces without their own
        std::vector<int> materials; // instanceMaterials()
    };
    struct Mesh {
        std::shared_ptr<const BuiltMesh> built; // null when not placed
        int material = -1;
        std::vector<int> faceMaterials;            // MeshDesc::faceMaterials, checked
        std::map<int, size_t> trianglesByMaterial; // of faceMaterials (-1: the rest); or empty
        std::string name;
    };
    int faceMaterial(const Instance& inst, uint32_t face) const {
        const std::vector<int>& own = meshes_[inst.mesh].faceMaterials;
        return face < own.size() && own[face] >= 0 ? own[face] : inst.material;
    }
    bool validRay(const Ray& ray, uint64_t tag) const;
    // Up to 8 rays as an Embree packet: valid[k] is -1 for a lane Embree traces (a ray that
    // validRay accepts), 0 for the rest (which get a well-formed idle ray). The rays' sources
    // are tags[k], or `tag` for all.
    void fillPacket(const Ray* rays, int lanes, uint64_t tag, const uint64_t* tags, int* valid,
                    RTCRay8* out) const;
    // An Embree hit as a SurfaceHit; false when there is none or it is unusable.
    // inKept: the hit is in kept_, else in top_.
    bool acceptHit(const Ray& ray, float t, float u, float v, unsigned geomId, unsigned instId,
                   unsigned primId, bool inKept, SurfaceHit* hit) const;
    const TriMesh& triangles(const Instance& inst) const { return meshes_[inst.mesh].built->tri; }

    RTCDevice device_ = nullptr;
    RTCScene top_ = nullptr;
    // The cache's scene of the meshes placed once (null: none), traced with top_, and the
    // World's hold on it.
    RTCScene kept_ = nullptr;
    std::shared_ptr<const void> keptLease_;
    std::vector<int> keptToInstance_; // kept_'s geomID -> instance
    bool topUsed_ = false;            // top_ holds geometry (kept_ may hold it all)
    std::vector<Mesh> meshes_;
    std::vector<Instance> instances_;
    std::vector<int> geomToInstance_; // top-level geomID -> instance
    std::vector<MaterialDesc> materials_;
    std::vector<MaterialRuntime> runtimes_;
    MaterialDesc fallbackMaterial_ = MaterialDesc::fallback();
    std::shared_ptr<TextureStore> textures_;
    std::vector<TextureHandle> textureHandles_;
    LightSet lights_;
    WorldStats stats_;
    Vec3 bmin_{0}, bmax_{0};
    // Largest ray coordinate that stays within Embree's range (its FLT_LARGE, 1.844e18) in
    // world space and in every instance's object space (build() lowers it per instance).
    float rayLimit_ = 1.844e18f;
};

} // namespace dermis
