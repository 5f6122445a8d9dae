#include "world.h"

#include "core/clock.h"
#include "core/log.h"
#include "core/rng.h"

#include <glm/gtc/matrix_inverse.hpp>

#include <algorithm>
#include <chrono>
#include <map>

namespace dermis {

namespace {

// Every geometry answers rays of mask bit 0 (all but shadow rays of linked lights), and those of
// bit k + 1 when it is in light-linking group k (Light::shadowRayMask).
unsigned geometryMask(const InstanceDesc& inst) {
    constexpr uint32_t groups = (1u << kMaxLightGroups) - 1;
    return 1u | ((inst.lightGroups & groups) << 1);
}

// A mesh's per-face materials with every index the scene has not replaced by -1 (the mesh's
// material), warned once; an array of another length than the faces is cut or padded.
std::vector<int> checkedFaceMaterials(const MeshDesc& mesh, size_t materialCount) {
    if (mesh.faceMaterials.empty()) return {};
    std::vector<int> out(mesh.faceVertexCounts.size(), -1);
    if (mesh.faceMaterials.size() != out.size())
        logWarning("mesh '" + mesh.name + "': " + std::to_string(mesh.faceMaterials.size()) +
                   " face materials for " + std::to_string(out.size()) +
                   " faces; the faces without one use the mesh's material");
    size_t bad = 0;
    for (size_t f = 0; f < std::min(out.size(), mesh.faceMaterials.size()); ++f) {
        const int m = mesh.faceMaterials[f];
        if (m >= 0 && size_t(m) < materialCount)
            out[f] = m;
        else
            bad += m != -1;
    }
    if (bad)
        logWarning("mesh '" + mesh.name + "': " + std::to_string(bad) +
                   " face material(s) out of range; those faces use the mesh's material");
    if (std::all_of(out.begin(), out.end(), [](int m) { return m < 0; })) out.clear();
    return out;
}

// How many of a built mesh's triangles each face material has (-1: the faces without one).
std::map<int, size_t> triangleCountByMaterial(const TriMesh& tri,
                                              const std::vector<int>& faceMaterials) {
    std::map<int, size_t> count;
    if (faceMaterials.empty()) return count;
    for (size_t t = 0; t < tri.triangleCount(); ++t) {
        const uint32_t face = t < tri.sourceFace.size() ? tri.sourceFace[t] : uint32_t(t);
        ++count[face < faceMaterials.size() ? faceMaterials[face] : -1];
    }
    return count;
}

// An instance's materials, the most used first (ties: lower index first), `base` standing for
// the faces without their own.
std::vector<int> materialsByUse(const std::map<int, size_t>& count, int base) {
    if (count.empty()) return {base};
    std::map<int, size_t> merged;
    for (const auto& [m, n] : count)
        merged[m >= 0 ? m : base] += n;
    std::vector<std::pair<int, size_t>> byUse(merged.begin(), merged.end());
    std::stable_sort(byUse.begin(), byUse.end(),
                     [](const auto& a, const auto& b) { return a.second > b.second; });
    std::vector<int> out;
    for (const auto& [m, n] : byUse)
        out.push_back(m);
    return out;
}

} // namespace

MeshPlan planMesh(const MeshDesc& in, const MaterialDesc& mat, float objectScale,
                  const WorldOptions& o, const TextureStore& store,
                  const std::vector<TextureHandle>& handles) {
    MeshPlan plan;
    plan.desc = in;
    MeshDesc& d = plan.desc;
    const DisplacementInput disp = mat.displacement;
    const bool displaced = disp.present() && size_t(disp.texture) < handles.size();
    if (displaced) {
        const TextureHandle h = handles[disp.texture];
        const int channel = std::clamp(disp.channel, 0, 3);
        plan.displacement = [&store, h, channel, disp](Vec2 uv, float footprint) {
            return (store.lookup(h, uv, footprint)[channel] - disp.midlevel) * disp.scale;
        };
        // Displacement moves the limit surface: a mesh without a scheme gets the smooth one.
        if (d.scheme == SubdivScheme::None) {
            const bool triangles = std::all_of(d.faceVertexCounts.begin(), d.faceVertexCounts.end(),
                                               [](int c) { return c == 3; });
            d.scheme = triangles ? SubdivScheme::Loop : SubdivScheme::CatmullClark;
        }
        // The displaced relief, in the cache's key: another map or scale is another mesh.
        d.cacheVersion =
            hashCombine(d.cacheVersion, hashCombine(uint64_t(h) << 8 | uint64_t(channel),
                                                    (uint64_t(floatToBits(disp.scale)) << 32) |
                                                        floatToBits(disp.midlevel)));
    }
    const bool refinable = d.scheme != SubdivScheme::None;
    if (o.refineLevelOverride >= 0 && refinable) {
        d.refineLevel = o.refineLevelOverride;
    } else if (o.targetEdgeLength > 0 && refinable) {
        plan.edgeLength = o.targetEdgeLength;
        if (o.edgeLengthInMm)
            plan.edgeLength *= std::max(mat.scattering.unitsPerMm, 1e-12f) / objectScale;
        d.refineLevel = refineLevelForEdgeLength(d, plan.edgeLength);
    } else if (displaced) {
        // One texel of the map (finer geometry holds no more relief), or the mesh's own level
        // when that is finer.
        const TextureHandle h = handles[disp.texture];
        const int res = std::max(store.width(h), store.height(h));
        double area = 0, uvArea = 0;
        size_t offset = 0;
        const bool uvPerCorner = d.uvs.size() == d.faceVertexIndices.size() &&
                                 (d.uvsFaceVarying || d.uvs.size() != d.positions.size());
        for (int n : d.faceVertexCounts) {
            if (n < 3 || offset + size_t(n) > d.faceVertexIndices.size()) break;
            for (int k = 1; k + 1 < n; ++k) {
                const size_t c[3] = {offset, offset + k, offset + k + 1};
                Vec3 p[3];
                Vec2 t[3];
                bool ok = true;
                for (int j = 0; j < 3; ++j) {
                    const int v = d.faceVertexIndices[c[j]];
                    const size_t ti = uvPerCorner ? c[j] : size_t(v);
                    ok = ok && v >= 0 && size_t(v) < d.positions.size() && ti < d.uvs.size();
                    if (!ok) break;
                    p[j] = d.positions[v];
                    t[j] = d.uvs[ti];
                }
                if (!ok) continue;
                area += 0.5 * glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
                uvArea += 0.5 * std::abs((t[1].x - t[0].x) * (t[2].y - t[0].y) -
                                         (t[2].x - t[0].x) * (t[1].y - t[0].y));
            }
            offset += size_t(n);
        }
        if (res > 0 && uvArea > 0 && area > 0) {
            plan.edgeLength = float(std::sqrt(area / uvArea) / res);
            d.refineLevel = std::max(d.refineLevel, refineLevelForEdgeLength(d, plan.edgeLength));
        }
    }
    // A budget of triangles: each level multiplies them by four.
    size_t base = 0;
    for (int c : d.faceVertexCounts)
        base += c == 3 ? 1 : c == 4 ? 2 : size_t(std::max(c, 0)) * 2;
    while (d.refineLevel > 0 &&
           base * (size_t(1) << (2 * std::min(d.refineLevel, 15))) > o.maxTrianglesPerMesh) {
        --d.refineLevel;
        logOnce(LogLevel::Warning, "budget:" + d.name,
                "mesh '" + d.name + "': refinement lowered to stay within " +
                    std::to_string(o.maxTrianglesPerMesh) + " triangles");
    }
    return plan;
}
World::World() : textures_(std::make_shared<TextureStore>()) {}

World::~World() {
    meshes_.clear(); // uncached meshes release their scenes before the device
    if (top_) rtcReleaseScene(top_);
    if (kept_) rtcReleaseScene(kept_);
    if (device_) rtcReleaseDevice(device_);
}

const MaterialDesc& World::material(int index) const {
    return index >= 0 && size_t(index) < materials_.size() ? materials_[index] : fallbackMaterial_;
}

bool World::build(const SceneDesc& scene, const WorldOptions& options, std::string* error) {
    GeometryCache* cache = options.cache;
    device_ = cache ? cache->device(error) : newEmbreeDevice(error);
    if (!device_) return false;
    if (cache) rtcRetainDevice(device_);

    const auto tTextures = std::chrono::steady_clock::now();
    if (options.textures) {
        textures_ = options.textures;
        textures_->beginBuild();
    }
    materials_ = scene.materials;
    textureHandles_.clear();
    runtimes_.clear();
    for (const TextureRef& ref : scene.textures)
        textureHandles_.push_back(textures_->add(ref));
    for (MaterialDesc& m : materials_) {
        // Texture indices past the list would read out of bounds: drop them.
        auto fix = [&](int& t) {
            if (t >= int(textureHandles_.size())) {
                logWarning("material '" + m.name + "': texture index out of range; ignored");
                t = -1;
            }
        };
        for (int* t :
             {&m.diffuseColor.texture, &m.emissiveColor.texture, &m.roughness.texture,
              &m.ior.texture, &m.opacity.texture, &m.normal.texture, &m.specularColor.texture,
              &m.metallic.texture, &m.clearcoat.texture, &m.clearcoatRoughness.texture,
              &m.specularIntensity.texture, &m.diffuseNormal[0].texture,
              &m.diffuseNormal[1].texture, &m.diffuseNormal[2].texture, &m.specularNormal.texture,
              &m.displacement.texture})
            fix(*t);
    }
    for (const MaterialDesc& m : materials_) {
        runtimes_.push_back(prepareMaterial(m, *textures_, scene.textures, textureHandles_));
        if (runtimes_.back().packedNormals >= 0)
            stats_.materialMemory.push_back(
                {m.name, textures_->packedBytes(runtimes_.back().packedNormals)});
    }
    // A shared store frees the versions of files this scene no longer reads.
    if (options.textures) stats_.texturesReleased = textures_->endBuild();
    stats_.textureBytes = textures_->residentBytes();
    stats_.textureSeconds = secondsSince(tTextures);

    // Validate placements first: how often each mesh is used decides instancing.
    std::vector<int> uses(scene.meshes.size(), 0);
    std::vector<InstanceDesc> placements;
    for (const InstanceDesc& inst : scene.instances) {
        if (inst.mesh < 0 || size_t(inst.mesh) >= scene.meshes.size()) {
            logWarning("instance of mesh " + std::to_string(inst.mesh) + ": no such mesh; ignored");
            continue;
        }
        const std::string& name = scene.meshes[inst.mesh].name;
        if (!isFinite(inst.transform) || !isAffine(inst.transform)) {
            logWarning("mesh '" + name + "': non-finite or projective transform; instance ignored");
            continue;
        }
        const float det = glm::determinant(Mat3(inst.transform));
        if (!(std::abs(det) > 1e-30f) || !std::isfinite(det)) {
            logWarning("mesh '" + name + "': singular transform; instance ignored");
            continue;
        }
        uses[inst.mesh]++;
        placements.push_back(inst);
    }
    // What each mesh's materials (its placements', its own, its faces') need of it: whether it
    // is closed where one is skin (the random walk warns where it is open; BuiltMesh::closed),
    // tangents where one has a tangent-space normal map.
    std::vector<bool> skin(scene.meshes.size(), false), tangents(scene.meshes.size(), false);
    auto noteMaterial = [&](size_t mesh, int m) {
        if (m < 0 || size_t(m) >= materials_.size()) return;
        if (materials_[m].type == MaterialType::Skin) skin[mesh] = true;
        if (readsTangents(materials_[m])) tangents[mesh] = true;
    };
    for (const InstanceDesc& inst : placements)
        noteMaterial(size_t(inst.mesh),
                     inst.material >= 0 ? inst.material : scene.meshes[inst.mesh].material);
    for (size_t i = 0; i < scene.meshes.size(); ++i)
        for (int m : scene.meshes[i].faceMaterials)
            noteMaterial(i, m);

    const auto tRefine = std::chrono::steady_clock::now();
    meshes_.resize(scene.meshes.size());
    // Meshes not from the cache: this World's own, still mutable (flattened below).
    std::vector<std::shared_ptr<BuiltMesh>> own(scene.meshes.size());
    if (cache) cache->beginBuild();
    // The material and object scale of each mesh's first placement: its displacement, and its
    // millimetres for a target edge length.
    std::vector<int> firstMaterial(scene.meshes.size(), -1);
    std::vector<float> firstScale(scene.meshes.size(), 1.0f);
    for (auto it = placements.rbegin(); it != placements.rend(); ++it) {
        firstMaterial[it->mesh] =
            it->material >= 0 ? it->material : scene.meshes[it->mesh].material;
        firstScale[it->mesh] = std::cbrt(std::abs(glm::determinant(Mat3(it->transform))));
    }
    for (size_t i = 0; i < scene.meshes.size(); ++i) {
        if (!uses[i]) continue;
        const auto tMesh = std::chrono::steady_clock::now();
        MeshPlan plan = planMesh(scene.meshes[i], material(firstMaterial[i]), firstScale[i],
                                 options, *textures_, textureHandles_);
        MeshDesc& d = plan.desc;
        d.needsTangents = tangents[i];
        const DisplacementFn* disp = plan.displacement ? &plan.displacement : nullptr;
        const bool needsClosed = skin[i];
        if (cache && d.cacheSlot != 0) {
            meshes_[i].built = cache->acquire(d, stats_.geometry, disp, uses[i] > 1, needsClosed);
        } else {
            own[i] = std::make_shared<BuiltMesh>();
            own[i]->tri = buildTriMesh(d, nullptr, disp);
            if (needsClosed) own[i]->closed = isClosedSurface(d);
            stats_.geometry.built++;
        }
        if (d.refineLevel > 0 || disp) {
            const TriMesh& t = own[i] ? own[i]->tri : meshes_[i].built->tri;
            stats_.refinements.push_back({d.name, d.refineLevel, disp != nullptr, plan.edgeLength,
                                          t.triangleCount(), t.bytes(), secondsSince(tMesh)});
        }
        meshes_[i].material = d.material;
        meshes_[i].name = d.name;
        for (int c : d.faceVertexCounts)
            stats_.inputTriangles += c > 2 ? size_t(c - 2) : 0;
        const BuiltMesh& b = own[i] ? *own[i] : *meshes_[i].built;
        meshes_[i].faceMaterials = checkedFaceMaterials(d, materials_.size());
        meshes_[i].trianglesByMaterial = triangleCountByMaterial(b.tri, meshes_[i].faceMaterials);
        stats_.outputTriangles += b.tri.triangleCount() * size_t(uses[i]);
    }
    if (cache) cache->endBuild();
    stats_.refineSeconds = secondsSince(tRefine) - stats_.geometry.bvhSeconds;

    const auto tBvh = std::chrono::steady_clock::now();
    top_ = rtcNewScene(device_);
    // Robust traversal always: Debian's Embree asserts on NaN hits that the fast mode can make.
    rtcSetSceneFlags(top_, RTC_SCENE_FLAG_ROBUST);
    if (cache) cache->beginKept(); // the meshes placed once: see geometry_cache.h
    bmin_ = Vec3(kInfinity);
    bmax_ = Vec3(-kInfinity);
    for (const InstanceDesc& inst : placements) {
        BuiltMesh* mine = own[inst.mesh].get();
        const BuiltMesh& mesh = mine ? *mine : *meshes_[inst.mesh].built;
        if (mesh.tri.triangleCount() == 0) continue;
        Instance in;
        in.desc = inst;
        in.mesh = inst.mesh;
        in.material = inst.material >= 0 ? inst.material : meshes_[inst.mesh].material;
        in.xf = inst.transform;
        in.normalXf = glm::inverseTranspose(Mat3(inst.transform));
        in.areaScale = std::abs(glm::determinant(Mat3(inst.transform)));
        // An identity placement is already in world space: its hits need no transform (the Hydra
        // delegate places every mesh as an instance, most at the identity).
        in.worldSpace = inst.transform == Mat4(1);
        unsigned geomId;
        bool inKept = false;
        if (uses[inst.mesh] == 1 && mine) {
            // Used once and not cached: bake the transform into the vertices (no instance
            // overhead; a cached mesh keeps its object-space BVH for the next build).
            in.worldSpace = true;
            TriMesh& t = mine->tri;
            for (Vec3& p : t.positions)
                p = Vec3(in.xf * Vec4(p, 1));
            for (Vec3& n : t.normals)
                n = safeNormalize(in.normalXf * n, Vec3(0, 0, 1));
            for (Vec4& tg : t.tangents)
                tg = Vec4(safeNormalize(Mat3(in.xf) * Vec3(tg), Vec3(1, 0, 0)), tg.w);
            RTCGeometry g = makeTriangleGeometry(device_, t);
            rtcSetGeometryMask(g, geometryMask(inst));
            rtcCommitGeometry(g);
            geomId = rtcAttachGeometry(top_, g);
            rtcReleaseGeometry(g);
            for (const Vec3& p : t.positions) {
                bmin_ = glm::min(bmin_, p);
                bmax_ = glm::max(bmax_, p);
            }
            in.xf = Mat4(1);
            in.normalXf = Mat3(1);
            in.areaScale = 1;
        } else if (uses[inst.mesh] == 1 && cache &&
                   cache->placeOnce(scene.meshes[inst.mesh].cacheSlot, mesh, in.xf,
                                    geometryMask(inst), stats_.geometry, &geomId)) {
            // Cached and used once: a world-space geometry of the cache's kept scene, traced as
            // fast as a flattened mesh; hits are computed from the object-space triangles.
            inKept = true;
            for (const Vec3& p : mesh.tri.positions) {
                const Vec3 w = Vec3(in.xf * Vec4(p, 1));
                bmin_ = glm::min(bmin_, w);
                bmax_ = glm::max(bmax_, w);
            }
        } else {
            // Embree intersects an instance with the ray in its object space, where
            // ||inverse(A)|| * (|o| + |t|) must stay within range: lower the ray limit to
            // match (with a factor 2 for rounding), or drop a transform too small to trace.
            // Embree inverts in float, so the matrix must also be far from singular relative
            // to its scale (a float determinant can pass the test above through cancellation
            // where the true one is 0) and have finite float cofactors: else its inverse is
            // infinite or NaN and so is the object-space ray (both found by fuzz_scene).
            const glm::dmat3 a = glm::dmat3(Mat3(in.xf));
            const double det = glm::determinant(a);
            const double scale = glm::length(a[0]) * glm::length(a[1]) * glm::length(a[2]);
            const Mat3 invF = glm::inverse(Mat3(in.xf));
            bool usable = std::isfinite(det) && std::abs(det) > 1e-6 * scale;
            for (int c = 0; c < 3; ++c)
                usable = usable && isFinite(invF[c]);
            const glm::dmat3 inv = usable ? glm::inverse(a) : glm::dmat3(0);
            double invNorm = 0, shift = 0;
            for (int r = 0; r < 3; ++r) {
                invNorm = std::max(
                    {invNorm, std::abs(inv[0][r]) + std::abs(inv[1][r]) + std::abs(inv[2][r]),
                     double(std::abs(invF[0][r])) + std::abs(invF[1][r]) + std::abs(invF[2][r])});
                shift = std::max(shift, double(std::abs(in.xf[3][r])));
            }
            const double limit =
                usable ? 0.5 * kEmbreeLarge / std::max(invNorm, 1.0) - shift : -1.0;
            if (!(limit >= 1.0)) {
                logWarning("mesh '" + scene.meshes[inst.mesh].name +
                           "': transform too small, too far out or too nearly singular to trace; "
                           "instance ignored");
                continue;
            }
            rayLimit_ = std::min(rayLimit_, float(limit));
            if (mine && !mine->scene) buildMeshBvh(device_, *mine);
            // A cached mesh placed once that the kept scene does not take.
            if (!mine && !mesh.scene) cache->ensureBvh(scene.meshes[inst.mesh].cacheSlot);
            RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
            rtcSetGeometryInstancedScene(g, mesh.scene);
            rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, &in.xf[0][0]);
            rtcSetGeometryMask(g, geometryMask(inst));
            rtcCommitGeometry(g);
            geomId = rtcAttachGeometry(top_, g);
            rtcReleaseGeometry(g);
            stats_.embreeInstances++;
            for (const Vec3& p : mesh.tri.positions) {
                const Vec3 w = Vec3(in.xf * Vec4(p, 1));
                bmin_ = glm::min(bmin_, w);
                bmax_ = glm::max(bmax_, w);
            }
        }
        topUsed_ = topUsed_ || !inKept;
        std::vector<int>& toInstance = inKept ? keptToInstance_ : geomToInstance_;
        if (toInstance.size() <= geomId) toInstance.resize(geomId + 1, -1);
        toInstance[geomId] = int(instances_.size());
        in.materials = materialsByUse(meshes_[inst.mesh].trianglesByMaterial, in.material);
        instances_.push_back(std::move(in));
    }
    for (size_t i = 0; i < own.size(); ++i)
        if (own[i]) meshes_[i].built = std::move(own[i]);
    rtcCommitScene(top_);
    if (cache) {
        kept_ = cache->endKept(&keptLease_);
        if (kept_) rtcRetainScene(kept_);
    }
    stats_.bvhSeconds = secondsSince(tBvh) + stats_.geometry.bvhSeconds;
    if (instances_.empty()) bmin_ = bmax_ = Vec3(0);
    stats_.meshes = int(scene.meshes.size());
    stats_.instances = int(instances_.size());

    lights_.build(scene.lights);
    stats_.lights = int(lights_.size());
    return true;
}

std::vector<std::string> World::openSkinMeshes() const {
    std::vector<std::string> open;
    std::vector<bool> checked(meshes_.size(), false);
    for (const Instance& inst : instances_) {
        const bool skin = std::any_of(inst.materials.begin(), inst.materials.end(), [&](int m) {
            return material(m).type == MaterialType::Skin;
        });
        if (checked[inst.mesh] || !skin) continue;
        checked[inst.mesh] = true;
        if (!meshes_[inst.mesh].built->closed.value_or(true))
            open.push_back(meshes_[inst.mesh].name);
    }
    return open;
}

bool World::validRay(const Ray& r, uint64_t tag) const {
    const auto inRange = [this](const Vec3& v) {
        return glm::all(glm::lessThanEqual(glm::abs(v), Vec3(rayLimit_)));
    };
    const float len2 = glm::dot(r.d, r.d);
    if (inRange(r.o) && inRange(r.d) && len2 > 0 && std::isfinite(len2) && r.tMin >= 0 &&
        !(r.tMax < r.tMin))
        return true;
    logOnce(
        LogLevel::Warning, "badray:" + std::to_string(tag),
        "invalid ray (NaN/Inf, or beyond the traceable range, origin or direction) from " +
            (tag == ~0ull ? std::string("the camera or a light") : "prim " + std::to_string(tag)) +
            "; not traced");
    return false;
}

bool World::intersect(const Ray& ray, SurfaceHit* hit, uint64_t tag) const {
    if (!validRay(ray, tag) || instances_.empty()) return false;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRayHit rh;
    rh.ray.org_x = ray.o.x;
    rh.ray.org_y = ray.o.y;
    rh.ray.org_z = ray.o.z;
    rh.ray.dir_x = ray.d.x;
    rh.ray.dir_y = ray.d.y;
    rh.ray.dir_z = ray.d.z;
    rh.ray.tnear = ray.tMin;
    rh.ray.tfar = std::isfinite(ray.tMax) ? ray.tMax : std::numeric_limits<float>::max();
    rh.ray.mask = ray.mask;
    rh.ray.time = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    if (kept_) rtcIntersect1(kept_, &ctx, &rh);
    bool inKept = kept_ && rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
    if (topUsed_) {
        // The World's own scene after the kept one: only a nearer hit replaces its hit.
        const RTCHit keptHit = rh.hit;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(top_, &ctx, &rh);
        if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID)
            inKept = false;
        else
            rh.hit = keptHit;
    }
    return acceptHit(ray, rh.ray.tfar, rh.hit.u, rh.hit.v, rh.hit.geomID, rh.hit.instID[0],
                     rh.hit.primID, inKept, hit);
}

bool World::acceptHit(const Ray& ray, float t, float u, float v, unsigned geomId, unsigned instId,
                      unsigned primId, bool inKept, SurfaceHit* hit) const {
    if (geomId == RTC_INVALID_GEOMETRY_ID) return false;
    // Without RTC_SCENE_FLAG_ROBUST, Embree reports a ray running along the edge of a triangle
    // whose plane holds it as a hit at t = 0/0 (found by fuzz_scene): no usable hit.
    if (!(t >= ray.tMin) || !std::isfinite(u) || !std::isfinite(v)) return false;
    const unsigned topId = instId != RTC_INVALID_GEOMETRY_ID ? instId : geomId;
    const std::vector<int>& toInstance = inKept ? keptToInstance_ : geomToInstance_;
    if (topId >= toInstance.size() || toInstance[topId] < 0) return false;
    surfacePoint(toInstance[topId], primId, u, v, hit);
    hit->t = t;
    return true;
}

namespace {
RTCIntersectContext coherentContext() {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    return ctx;
}
} // namespace

void World::fillPacket(const Ray* rays, int lanes, uint64_t tag, const uint64_t* tags, int* valid,
                       RTCRay8* out) const {
    Ray idle; // a well-formed ray for the lanes Embree skips
    idle.o = Vec3(0);
    idle.d = Vec3(0, 0, 1);
    for (int k = 0; k < 8; ++k) {
        const Ray* ray = k < lanes ? &rays[k] : nullptr;
        valid[k] = ray && !instances_.empty() && validRay(*ray, tags ? tags[k] : tag) ? -1 : 0;
        const Ray& r = valid[k] ? *ray : idle;
        out->org_x[k] = r.o.x;
        out->org_y[k] = r.o.y;
        out->org_z[k] = r.o.z;
        out->dir_x[k] = r.d.x;
        out->dir_y[k] = r.d.y;
        out->dir_z[k] = r.d.z;
        out->tnear[k] = r.tMin;
        out->tfar[k] = std::isfinite(r.tMax) ? r.tMax : std::numeric_limits<float>::max();
        out->mask[k] = r.mask;
        out->time[k] = 0;
        out->flags[k] = 0;
        out->id[k] = unsigned(k);
    }
}

void World::occludedCoherent(const Ray* rays, int count, bool* occluded,
                             const uint64_t* tags) const {
    RTCIntersectContext ctx = coherentContext();
    for (int first = 0; first < count; first += 8) {
        const int lanes = std::min(8, count - first);
        alignas(32) RTCRay8 r;
        alignas(32) int valid[8];
        fillPacket(rays + first, lanes, ~0ull, tags ? tags + first : nullptr, valid, &r);
        if (kept_) rtcOccluded8(valid, kept_, &ctx, &r);
        if (topUsed_) {
            alignas(32) int open[8]; // the rays the kept scene did not stop
            for (int k = 0; k < 8; ++k)
                open[k] = valid[k] && !(r.tfar[k] < 0) ? -1 : 0;
            rtcOccluded8(open, top_, &ctx, &r);
        }
        for (int k = 0; k < lanes; ++k)
            occluded[first + k] = valid[k] && r.tfar[k] < 0;
    }
}

void World::intersectCoherent(const Ray* rays, int count, SurfaceHit* hits, bool* found,
                              uint64_t tag) const {
    RTCIntersectContext ctx = coherentContext();
    for (int first = 0; first < count; first += 8) {
        const int lanes = std::min(8, count - first);
        alignas(32) RTCRayHit8 rh;
        alignas(32) int valid[8];
        fillPacket(rays + first, lanes, tag, nullptr, valid, &rh.ray);
        for (int k = 0; k < 8; ++k) {
            rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
        }
        if (kept_) rtcIntersect8(valid, kept_, &ctx, &rh);
        bool inKept[8];
        for (int k = 0; k < 8; ++k)
            inKept[k] = kept_ && rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
        if (topUsed_) {
            // The World's own scene after the kept one: only a nearer hit replaces its hit.
            alignas(32) const RTCHit8 keptHit = rh.hit;
            for (int k = 0; k < 8; ++k) {
                rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
            }
            rtcIntersect8(valid, top_, &ctx, &rh);
            for (int k = 0; k < 8; ++k) {
                if (rh.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID) {
                    inKept[k] = false;
                    continue;
                }
                rh.hit.geomID[k] = keptHit.geomID[k];
                rh.hit.instID[0][k] = keptHit.instID[0][k];
                rh.hit.primID[k] = keptHit.primID[k];
                rh.hit.u[k] = keptHit.u[k];
                rh.hit.v[k] = keptHit.v[k];
            }
        }
        for (int k = 0; k < lanes; ++k)
            found[first + k] =
                valid[k] && acceptHit(rays[first + k], rh.ray.tfar[k], rh.hit.u[k], rh.hit.v[k],
                                      rh.hit.geomID[k], rh.hit.instID[0][k], rh.hit.primID[k],
                                      inKept[k], &hits[first + k]);
    }
}

size_t World::triangleCount(int instance) const {
    return triangles(instances_[instance]).triangleCount();
}

float World::triangleArea(int instance, uint32_t tri) const {
    const Instance& inst = instances_[instance];
    const TriMesh& m = triangles(inst);
    const uint32_t* idx = &m.indices[3 * size_t(tri)];
    Vec3 p[3];
    for (int k = 0; k < 3; ++k)
        p[k] = inst.worldSpace ? m.positions[idx[k]] : Vec3(inst.xf * Vec4(m.positions[idx[k]], 1));
    return 0.5f * glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
}

void World::surfacePoint(int ii, uint32_t tri, float b1, float b2, SurfaceHit* hit) const {
    const Instance& inst = instances_[ii];
    const TriMesh& m = triangles(inst);
    const float b0 = 1 - b1 - b2;
    const uint32_t* idx = &m.indices[3 * tri];
    const Vec3 &p0 = m.positions[idx[0]], &p1 = m.positions[idx[1]], &p2 = m.positions[idx[2]];
    // Hit point from barycentrics, with its rounding error bound (pbrt-v3 3.9.4).
    Vec3 p = b0 * p0 + b1 * p1 + b2 * p2;
    Vec3 err = gammaBound(7) * (glm::abs(b0 * p0) + glm::abs(b1 * p1) + glm::abs(b2 * p2));
    Vec3 ng = glm::cross(p1 - p0, p2 - p0);
    const size_t c = 3 * size_t(tri);
    Vec3 ns = b0 * m.normals[c] + b1 * m.normals[c + 1] + b2 * m.normals[c + 2];
    // A mesh without tangents has no material that reads them (MeshDesc::needsTangents).
    const bool tangents = !m.tangents.empty();
    Vec4 tg =
        tangents ? b0 * m.tangents[c] + b1 * m.tangents[c + 1] + b2 * m.tangents[c + 2] : Vec4(0);
    if (!inst.worldSpace) {
        p = transformPointWithError(inst.xf, p, err, &err);
        ng = inst.normalXf * ng;
        ns = inst.normalXf * ns;
        tg = Vec4(Mat3(inst.xf) * Vec3(tg), tg.w);
    }
    hit->t = 0;
    hit->p = p;
    hit->pError = err;
    hit->ng = safeNormalize(ng, Vec3(0, 0, 1));
    hit->ns = safeNormalize(ns, hit->ng);
    hit->tangent = Vec4(safeNormalize(Vec3(tg), Frame(hit->ns).t), tangents ? m.tangents[c].w : 1);
    hit->hasUv = !m.uvs.empty();
    if (hit->hasUv) {
        const Vec2 &t0 = m.uvs[c], &t1 = m.uvs[c + 1], &t2 = m.uvs[c + 2];
        hit->uv = b0 * t0 + b1 * t1 + b2 * t2;
        const float uvArea =
            std::abs((t1.x - t0.x) * (t2.y - t0.y) - (t2.x - t0.x) * (t1.y - t0.y));
        const float worldArea = glm::length(ng) * inst.areaScale;
        hit->uvPerWorld = worldArea > 0 ? std::sqrt(uvArea / worldArea) : 0;
    }
    hit->b1 = b1;
    hit->b2 = b2;
    hit->instance = ii;
    hit->triangle = tri;
    hit->face = tri < m.sourceFace.size() ? m.sourceFace[tri] : tri;
    hit->material = faceMaterial(inst, hit->face);
}

std::vector<RTCScene> World::embreeScenes() const {
    std::vector<RTCScene> out;
    if (kept_) out.push_back(kept_);
    if (topUsed_ || !kept_) out.push_back(top_);
    return out;
}

PrimvarPoint World::primvarsAt(const SurfaceHit& hit) const {
    PrimvarPoint at;
    if (hit.instance < 0 || size_t(hit.instance) >= instances_.size()) return at;
    const TriMesh& m = triangles(instances_[hit.instance]);
    if (m.primvars.empty()) return at;
    at.channels = &m.primvars;
    at.corner = 3 * size_t(hit.triangle);
    at.b1 = hit.b1;
    at.b2 = hit.b2;
    return at;
}

int World::triangleMaterial(int instance, uint32_t tri) const {
    const Instance& inst = instances_[instance];
    const TriMesh& m = triangles(inst);
    return faceMaterial(inst, tri < m.sourceFace.size() ? m.sourceFace[tri] : tri);
}

bool World::occluded(const Ray& ray, uint64_t tag) const {
    if (!validRay(ray, tag) || instances_.empty()) return false;
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    r.org_x = ray.o.x;
    r.org_y = ray.o.y;
    r.org_z = ray.o.z;
    r.dir_x = ray.d.x;
    r.dir_y = ray.d.y;
    r.dir_z = ray.d.z;
    r.tnear = ray.tMin;
    r.tfar = std::isfinite(ray.tMax) ? ray.tMax : std::numeric_limits<float>::max();
    r.mask = ray.mask;
    r.time = 0;
    r.flags = 0;
    if (kept_) {
        rtcOccluded1(kept_, &ctx, &r);
        if (r.tfar < 0) return true;
    }
    if (topUsed_) rtcOccluded1(top_, &ctx, &r);
    return r.tfar < 0;
}

} // namespace dermis
