#include "geometry_cache.h"

#include "core/log.h"

#include <chrono>
#include <cstring>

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
    releaseKept();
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
                                                        bool instanced, bool needsClosed) {
    Entry& e = entries_[desc.cacheSlot];
    const bool known = e.mesh != nullptr;
    e.used = true;
    if (known && e.version == desc.cacheVersion && e.refineLevel == desc.refineLevel) {
        if (needsClosed && !e.mesh->closed) e.mesh->closed = isClosedSurface(desc);
        TriMesh& tri = e.mesh->tri;
        if (desc.needsTangents && tri.tangents.size() != tri.indices.size()) computeTangents(tri);
        if (instanced && !e.mesh->scene && !e.mesh->tri.indices.empty()) {
            const auto t0 = std::chrono::steady_clock::now();
            buildMeshBvh(device_, *e.mesh);
            counts.bvhSeconds +=
                std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        }
        counts.reused++;
        return e.mesh;
    }
    auto fresh = std::make_shared<BuiltMesh>();
    fresh->tri = buildTriMesh(desc, nullptr, displacement);
    if (needsClosed) fresh->closed = isClosedSurface(desc);
    fresh->generation = ++generations_;
    BuiltMesh* old = e.mesh.get();
    const auto t0 = std::chrono::steady_clock::now();
    // The same triangles (new points) and no World still reading the old arrays: refitted,
    // here (a bottom-level BVH) and in the top level (placeOnce).
    const bool refit = known && e.mesh.use_count() == 1 &&
                       old->tri.positions.size() == fresh->tri.positions.size() &&
                       old->tri.indices == fresh->tri.indices && !fresh->tri.indices.empty();
    if (refit && old->scene) {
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
    } else if (instanced && !fresh->tri.indices.empty()) {
        buildMeshBvh(device_, *fresh);
    }
    if (!fresh->tri.indices.empty()) (refit ? counts.refit : counts.built)++;
    counts.bvhSeconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    e.version = desc.cacheVersion;
    e.refineLevel = desc.refineLevel;
    e.mesh = std::move(fresh);
    return e.mesh;
}

void GeometryCache::releaseKept() {
    for (auto& [slot, p] : placements_)
        rtcReleaseGeometry(p.geometry); // the scene keeps its own references
    placements_.clear();
    if (kept_) rtcReleaseScene(kept_); // a World that still traces it keeps it
    kept_ = nullptr;
    keptLease_.reset();
}

void GeometryCache::beginKept() {
    if (kept_ && keptLease_.use_count() > 1) releaseKept();
    if (!kept_) {
        kept_ = rtcNewScene(device_);
        // Robust traversal always: Debian's Embree asserts on NaN hits that the fast mode can
        // make. Dynamic: Embree's two-level build, which keeps the BVHs of unchanged geometry.
        rtcSetSceneFlags(kept_, RTCSceneFlags(RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_DYNAMIC));
        // Low: the top level over the geometries' BVHs is built quickly, and only then does
        // Embree refit a geometry of RTC_BUILD_QUALITY_REFIT (at medium it builds it again:
        // 0.24 s against 0.016 s for a million triangles). Each geometry's own BVH is built
        // with SAH all the same.
        rtcSetSceneBuildQuality(kept_, RTC_BUILD_QUALITY_LOW);
        keptLease_ = std::make_shared<int>(0);
    }
    for (auto& [slot, p] : placements_)
        p.used = false;
}

namespace {
// Whether some triangle's vertices lie within a box too small for a bound to be positive (all
// equal, or apart by less than a normal float: Embree flushes denormals to zero).
bool hasPointTriangle(const std::vector<Vec3>& p, const std::vector<uint32_t>& indices) {
    constexpr float kTiny = 1e-30f;
    for (size_t c = 0; c + 2 < indices.size(); c += 3) {
        const Vec3 &a = p[indices[c]], &b = p[indices[c + 1]], &d = p[indices[c + 2]];
        const Vec3 extent = glm::max(glm::max(a, b), d) - glm::min(glm::min(a, b), d);
        if (!(std::max({extent.x, extent.y, extent.z}) >= kTiny)) return true;
    }
    return false;
}
} // namespace

bool GeometryCache::placeOnce(uint64_t slot, const BuiltMesh& mesh, const Mat4& xf, uint32_t mask,
                              GeometryCounts& counts, unsigned* geomId) {
    const TriMesh& t = mesh.tri;
    auto found = placements_.find(slot);
    Placement* p = found != placements_.end() ? &found->second : nullptr;
    if (p && p->generation == mesh.generation && p->xf == xf && p->mask == mask) {
        p->used = true;
        *geomId = p->geomId;
        counts.placedKept++;
        return true;
    }
    std::vector<Vec3> world(t.positions.size());
    for (size_t i = 0; i < world.size(); ++i) {
        world[i] = Vec3(xf * Vec4(t.positions[i], 1)); // as World bakes an uncached mesh
        if (!glm::all(glm::lessThan(glm::abs(world[i]), Vec3(0.5f * kEmbreeLarge))))
            return false; // NaN too
    }
    if (t.indices.empty() || hasPointTriangle(world, t.indices)) return false;
    // The same triangles: new vertices into the buffers Embree has, and a refit.
    const bool sameTriangles =
        p && p->vertices == world.size() && p->triangles == t.triangleCount() &&
        std::memcmp(rtcGetGeometryBufferData(p->geometry, RTC_BUFFER_TYPE_INDEX, 0),
                    t.indices.data(), t.indices.size() * sizeof(uint32_t)) == 0;
    if (p && !sameTriangles) {
        rtcDetachGeometry(kept_, p->geomId);
        rtcReleaseGeometry(p->geometry);
        placements_.erase(found);
        p = nullptr;
    }
    if (!p) {
        Placement fresh;
        fresh.geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
        // Embree's own buffers, padded for its SSE loads past the last vertex.
        rtcSetNewGeometryBuffer(fresh.geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                sizeof(Vec3), world.size());
        auto* indices = static_cast<uint32_t*>(
            rtcSetNewGeometryBuffer(fresh.geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                    3 * sizeof(uint32_t), t.triangleCount()));
        std::memcpy(indices, t.indices.data(), t.indices.size() * sizeof(uint32_t));
        // Refitted, not rebuilt, when its vertices change.
        rtcSetGeometryBuildQuality(fresh.geometry, RTC_BUILD_QUALITY_REFIT);
        fresh.vertices = world.size();
        fresh.triangles = t.triangleCount();
        fresh.geomId = rtcAttachGeometry(kept_, fresh.geometry);
        p = &placements_.emplace(slot, fresh).first->second;
        counts.placedBuilt++;
    } else {
        rtcUpdateGeometryBuffer(p->geometry, RTC_BUFFER_TYPE_VERTEX, 0);
        counts.placedRefit++;
    }
    std::memcpy(rtcGetGeometryBufferData(p->geometry, RTC_BUFFER_TYPE_VERTEX, 0), world.data(),
                world.size() * sizeof(Vec3));
    rtcSetGeometryMask(p->geometry, mask);
    rtcCommitGeometry(p->geometry);
    p->generation = mesh.generation;
    p->xf = xf;
    p->mask = mask;
    p->used = true;
    *geomId = p->geomId;
    return true;
}

void GeometryCache::ensureBvh(uint64_t slot) {
    auto it = entries_.find(slot);
    if (it != entries_.end() && it->second.mesh && !it->second.mesh->scene &&
        !it->second.mesh->tri.indices.empty())
        buildMeshBvh(device_, *it->second.mesh);
}

RTCScene GeometryCache::endKept(std::shared_ptr<const void>* lease) {
    for (auto it = placements_.begin(); it != placements_.end();) {
        if (it->second.used) {
            ++it;
            continue;
        }
        rtcDetachGeometry(kept_, it->second.geomId);
        rtcReleaseGeometry(it->second.geometry);
        it = placements_.erase(it);
    }
    rtcCommitScene(kept_);
    *lease = keptLease_;
    return placements_.empty() ? nullptr : kept_;
}

} // namespace dermis
