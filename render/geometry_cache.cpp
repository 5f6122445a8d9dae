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

RTCGeometry makeTriangleGeometry(RTCDevice device, TriMesh& m) {
    // Embree reads the arrays in place and needs a 16-byte readable tail after the last
    // vertex (SSE loads).
    m.positions.reserve(m.positions.size() + 2);
    RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, m.positions.data(),
                               0, sizeof(Vec3), m.positions.size());
    rtcSetSharedGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, m.indices.data(), 0,
                               3 * sizeof(uint32_t), m.triangleCount());
    rtcCommitGeometry(g);
    return g;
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
                                                        const DisplacementFn* displacement) {
    Entry& e = entries_[desc.cacheSlot];
    const bool known = e.mesh != nullptr;
    e.used = true;
    if (known && e.version == desc.cacheVersion && e.refineLevel == desc.refineLevel) {
        counts.reused++;
        return e.mesh;
    }
    auto fresh = std::make_shared<BuiltMesh>();
    fresh->tri = buildTriMesh(desc, nullptr, displacement);
    fresh->closed = isClosedSurface(desc);
    BuiltMesh* old = e.mesh.get();
    const auto t0 = std::chrono::steady_clock::now();
    // Refit in place when the triangles are the same and no World still reads the old arrays.
    const bool refit = known && e.mesh.use_count() == 1 && old->scene &&
                       old->tri.positions.size() == fresh->tri.positions.size() &&
                       old->tri.indices == fresh->tri.indices && !fresh->tri.indices.empty();
    if (refit) {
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
    } else if (!fresh->tri.indices.empty()) {
        buildMeshBvh(device_, *fresh);
        counts.built++;
    }
    counts.bvhSeconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    e.version = desc.cacheVersion;
    e.refineLevel = desc.refineLevel;
    e.mesh = std::move(fresh);
    return e.mesh;
}

} // namespace dermis
