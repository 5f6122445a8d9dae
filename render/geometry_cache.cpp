#include "geometry_cache.h"

#include "core/log.h"

#include <chrono>

namespace dermis {

namespace {
void embreeError(void*, RTCError code, const char* str) {
    logOnce(LogLevel::Error, std::string("embree:") + std::to_string(int(code)),
            std::string("Embree: ") + (str ? str : "unknown error"));
}
} // namespace

RTCDevice newEmbreeDevice(std::string* error) {
    RTCDevice device = rtcNewDevice("verbose=0");
    if (!device) {
        *error = "Embree device could not be created (error " +
                 std::to_string(int(rtcGetDeviceError(nullptr))) + ")";
        return nullptr;
    }
    rtcSetDeviceErrorFunction(device, embreeError, nullptr);
    return device;
}

BuiltMesh::~BuiltMesh() {
    if (scene) rtcReleaseScene(scene);
}

RTCGeometry makeTriangleGeometry(RTCDevice device, std::vector<Vec3>& positions,
                                 const std::vector<uint32_t>& indices) {
    // Embree reads the arrays in place and needs a 16-byte readable tail after the last
    // vertex (SSE loads).
    positions.reserve(positions.size() + 2);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, positions.data(), 0,
                               sizeof(Vec3), positions.size());
    // Embree only reads the index buffer.
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                               const_cast<uint32_t*>(indices.data()), 0, 3 * sizeof(uint32_t),
                               indices.size() / 3);
    rtcCommitGeometry(g);
    return g;
}

RTCGeometry makeTriangleGeometry(RTCDevice device, TriMesh& m) {
    return makeTriangleGeometry(device, m.positions, m.indices);
}

void buildMeshBvh(RTCDevice device, BuiltMesh& mesh) {
    mesh.scene = rtcNewScene(device);
    // Robust traversal always: Debian's Embree asserts on NaN hits that the fast mode can make.
    rtcSetSceneFlags(mesh.scene, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry g = makeTriangleGeometry(device, mesh.tri);
    rtcAttachGeometry(mesh.scene, g);
    rtcReleaseGeometry(g);
    rtcCommitScene(mesh.scene);
}

GeometryCache::~GeometryCache() {
    if (top_) rtcReleaseScene(top_);
    entries_.clear(); // the scenes before their device
    if (device_) rtcReleaseDevice(device_);
}

RTCDevice GeometryCache::device(std::string* error) {
    if (!device_) device_ = newEmbreeDevice(error);
    return device_;
}

void GeometryCache::beginBuild() {
    for (auto& [slot, e] : entries_)
        e.used = false;
}

void GeometryCache::endBuild() {
    for (auto it = entries_.begin(); it != entries_.end();)
        it = it->second.used ? std::next(it) : entries_.erase(it);
}

std::shared_ptr<const BuiltMesh> GeometryCache::acquire(const MeshDesc& desc,
                                                        GeometryCounts& counts,
                                                        const DisplacementFn* displacement,
                                                        bool instanced) {
    Entry& e = entries_[desc.cacheSlot];
    const bool known = e.mesh != nullptr;
    e.used = true;
    if (known && e.version == desc.cacheVersion && e.refineLevel == desc.refineLevel) {
        counts.reused++;
        // Placed once before, more often now. No World traces the mesh's points (a flattened
        // one traces its copy) and the tail pad is reserved: building the BVH moves nothing.
        if (instanced && !e.mesh->scene && !e.mesh->tri.indices.empty()) {
            const auto t0 = std::chrono::steady_clock::now();
            buildMeshBvh(device_, *e.mesh);
            counts.bvhSeconds +=
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
        return e.mesh;
    }
    auto fresh = std::make_shared<BuiltMesh>();
    fresh->tri = buildTriMesh(desc, nullptr, displacement);
    fresh->tri.positions.reserve(fresh->tri.positions.size() + 2); // Embree's tail pad
    fresh->closed = isClosedSurface(desc);
    BuiltMesh* old = e.mesh.get();
    const auto t0 = std::chrono::steady_clock::now();
    const bool sameTriangles = known && old->tri.positions.size() == fresh->tri.positions.size() &&
                               old->tri.indices == fresh->tri.indices &&
                               !fresh->tri.indices.empty();
    // Refit in place when the triangles are the same and no World still reads the old arrays.
    const bool refit = sameTriangles && e.mesh.use_count() == 1 && old->scene;
    if (sameTriangles && !old->scene && !instanced) {
        counts.refit++; // no BVH of its own: the world-space copy is refitted (placeFlattened)
    } else if (refit) {
        // Keep the buffers Embree reads: new positions into the old array, then both arrays
        // move to the new mesh with the BVH.
        std::copy(fresh->tri.positions.begin(), fresh->tri.positions.end(),
                  old->tri.positions.begin());
        fresh->tri.positions.swap(old->tri.positions);
        fresh->tri.indices.swap(old->tri.indices);
        fresh->scene = old->scene;
        old->scene = nullptr;
        RTCGeometry g = rtcGetGeometry(fresh->scene, 0);
        rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0);
        rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_REFIT);
        rtcCommitGeometry(g);
        rtcCommitScene(fresh->scene);
        counts.refit++;
    } else {
        if (instanced && !fresh->tri.indices.empty()) buildMeshBvh(device_, *fresh);
        counts.built++;
    }
    counts.bvhSeconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    e.version = desc.cacheVersion;
    e.refineLevel = desc.refineLevel;
    e.mesh = std::move(fresh);
    return e.mesh;
}

RTCScene GeometryCache::beginTopLevel() {
    if (topLent_ || !device_) return nullptr;
    if (!top_) {
        top_ = rtcNewScene(device_);
        // Dynamic: each geometry keeps its own BVH between commits, so a commit builds only
        // the geometries attached or changed since, and the level above them. Robust as every
        // scene here (Debian's Embree asserts on NaN hits that the fast mode can make).
        rtcSetSceneFlags(top_, RTC_SCENE_FLAG_DYNAMIC | RTC_SCENE_FLAG_ROBUST);
        // Low quality at the scene level is what makes Embree build two levels, and use each
        // geometry's own quality for its BVH (REFIT for the world-space copies).
        rtcSetSceneBuildQuality(top_, RTC_BUILD_QUALITY_LOW);
    }
    for (unsigned id : transient_)
        rtcDetachGeometry(top_, id);
    transient_.clear();
    for (auto& [slot, f] : flat_)
        f.used = false;
    topLent_ = true;
    return top_;
}

GeometryCache::Flattened GeometryCache::placeFlattened(uint64_t slot,
                                                       const std::shared_ptr<const BuiltMesh>& mesh,
                                                       const Mat4& transform,
                                                       GeometryCounts& counts) {
    FlatEntry& f = flat_[slot];
    f.used = true;
    const bool known = f.mesh != nullptr;
    if (known && f.mesh == mesh && f.transform == transform) return {f.geomId, &f.positions};
    const std::vector<Vec3>& local = mesh->tri.positions;
    // The same triangles (a transform edit, or points moved): new points in the same array,
    // and a refit of the geometry's BVH.
    const bool refit = known && f.positions.size() == local.size() &&
                       (f.mesh == mesh || f.mesh->tri.indices == mesh->tri.indices);
    if (!refit) {
        if (known) rtcDetachGeometry(top_, f.geomId);
        f.positions.assign(local.size(), Vec3(0));
    }
    for (size_t i = 0; i < local.size(); ++i)
        f.positions[i] = Vec3(transform * Vec4(local[i], 1)); // as a flattened World bakes them
    if (refit) {
        RTCGeometry g = rtcGetGeometry(top_, f.geomId);
        if (f.mesh != mesh) // the same indices, in the new mesh's array (the old one goes)
            rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                       const_cast<uint32_t*>(mesh->tri.indices.data()), 0,
                                       3 * sizeof(uint32_t), mesh->tri.triangleCount());
        rtcUpdateGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0);
        rtcCommitGeometry(g);
        if (f.mesh == mesh) counts.moved++;
    } else {
        RTCGeometry g = makeTriangleGeometry(device_, f.positions, mesh->tri.indices);
        rtcSetGeometryBuildQuality(g, RTC_BUILD_QUALITY_REFIT);
        rtcCommitGeometry(g);
        f.geomId = rtcAttachGeometry(top_, g);
        rtcReleaseGeometry(g);
    }
    f.mesh = mesh;
    f.transform = transform;
    return {f.geomId, &f.positions};
}

unsigned GeometryCache::attachForThisBuild(RTCGeometry geometry) {
    const unsigned id = rtcAttachGeometry(top_, geometry);
    transient_.push_back(id);
    return id;
}

void GeometryCache::commitTopLevel() {
    for (auto it = flat_.begin(); it != flat_.end();) {
        if (it->second.used) {
            ++it;
            continue;
        }
        rtcDetachGeometry(top_, it->second.geomId);
        it = flat_.erase(it);
    }
    rtcCommitScene(top_);
}

void GeometryCache::releaseTopLevel() {
    topLent_ = false;
}

} // namespace dermis
