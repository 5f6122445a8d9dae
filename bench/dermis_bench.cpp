// dermis-bench: figures for the engine, compared as ratios within one run (--help lists them).
// The head is the shipped Lee Perry-Smith scan ("Infinite, 3D Head Scan" by Lee Perry-Smith,
// Infinite Realities, CC BY 3.0); a render of it carries that attribution.
#include "study.h"

#include "apps/head_asset.h"
#include "apps/head_demo.h"
#include "core/cli.h"
#include "preprocess/truth.h"

#include "core/log.h"
#include "core/memory.h"
#include "core/metrics.h"
#include "render/dipole_cache.h"
#include "render/framing.h"
#include "render/geometry_cache.h"
#include "render/gltf_loader.h"
#include "render/output.h"
#include "render/renderer.h"
#include "render/walk_profile.h"
#include "shading/packed_texture.h"

#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <glm/gtc/matrix_transform.hpp>
#include <tbb/task_arena.h>

#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>

using namespace dermis;
namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}
struct Options {
    std::string head = shippedHead().path;
    int size = 0, spp = 0; // 0: the benchmark's own default
    int refineLevel = 0;   // trace: the head refined (Loop) to this level
};

bool loadHead(const Options& o, SceneDesc* s) {
    if (!fs::exists(o.head)) {
        std::printf("skipped: the head scan is absent (%s)\n", o.head.c_str());
        return false;
    }
    const std::string err = loadGltf(o.head, GltfLoadOptions(), s);
    if (!err.empty()) {
        std::fprintf(stderr, "%s\n", err.c_str());
        return false;
    }
    return true;
}

int benchTrace(const Options& o) {
    SceneDesc scene;
    if (!loadHead(o, &scene)) return 0;
    if (o.refineLevel > 0)
        for (MeshDesc& m : scene.meshes) {
            m.scheme = SubdivScheme::Loop;
            m.refineLevel = o.refineLevel;
        }
    World world;
    std::string err;
    world.build(scene, WorldOptions(), &err);
    const int n = o.size;
    CameraDesc cd = frameBounds(world.boundsMin(), world.boundsMax(), 30, 1);
    cd.verticalFovDegrees = 16; // the bounding sphere is loose: zoom so the face fills the frame
    const Camera cam(cd, n, n);
    std::vector<Ray> rays;
    rays.reserve(size_t(n) * n);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x)
            rays.push_back(cam.generateRay(x + 0.5f, y + 0.5f, Vec2(0.5f)));
    const Vec3 toLight = glm::normalize(Vec3(0.4f, 0.7f, 0.6f));

    // Bare loop: the same camera rays, closest hit, then a shadow ray from o + t d nudged
    // by a fixed epsilon (what a minimal renderer does), through each of a World's scenes.
    auto bare = [&](const std::vector<RTCScene>& scenes, size_t* hits) {
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        size_t h = 0;
        for (const Ray& r : rays) {
            RTCRayHit rh{};
            rh.ray.org_x = r.o.x, rh.ray.org_y = r.o.y, rh.ray.org_z = r.o.z;
            rh.ray.dir_x = r.d.x, rh.ray.dir_y = r.d.y, rh.ray.dir_z = r.d.z;
            rh.ray.tnear = r.tMin;
            rh.ray.tfar = std::isfinite(r.tMax) ? r.tMax : 3e38f;
            rh.ray.mask = ~0u;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            for (RTCScene rtc : scenes) // a later scene's hit only where nearer
                rtcIntersect1(rtc, &ctx, &rh);
            if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) continue;
            ++h;
            const Vec3 ng = glm::normalize(Vec3(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
            const Vec3 p =
                r.o + rh.ray.tfar * r.d + ng * (glm::dot(ng, toLight) > 0 ? 1e-4f : -1e-4f);
            RTCRay s{};
            s.org_x = p.x, s.org_y = p.y, s.org_z = p.z;
            s.dir_x = toLight.x, s.dir_y = toLight.y, s.dir_z = toLight.z;
            s.tnear = 0;
            s.tfar = 3e38f;
            s.mask = ~0u;
            for (RTCScene rtc : scenes)
                if (!(s.tfar < 0)) rtcOccluded1(rtc, &ctx, &s);
        }
        *hits = h;
    };
    // Engine: World::intersect (validation, hit point from barycentrics with its error bound,
    // interpolated normal, tangent, uv) and World::occluded from the error-bound offset origin.
    auto engine = [&](const World& w, size_t* hits) {
        size_t h = 0;
        for (const Ray& r : rays) {
            SurfaceHit hit;
            if (!w.intersect(r, &hit)) continue;
            ++h;
            Ray s;
            s.o = offsetRayOrigin(hit.p, hit.pError, hit.ng, toLight);
            s.d = toLight;
            w.occluded(s);
        }
        *hits = h;
    };
    // The engine as the renderer traces camera rays: 16 at a time through Embree's packets
    // (World::intersectCoherent; the renderer takes a pixel's samples, here 16 neighbours in a
    // row), and their hits' shadow rays together too (World::occludedCoherent), or each alone.
    auto enginePackets = [&](const World& w, bool shadowPackets, size_t* hits, size_t* shadowed) {
        constexpr int kBatch = 16;
        SurfaceHit hs[kBatch];
        bool found[kBatch], occluded[kBatch];
        Ray shadows[kBatch];
        size_t h = 0, dark = 0;
        for (size_t b = 0; b < rays.size(); b += kBatch) {
            const int count = int(std::min<size_t>(kBatch, rays.size() - b));
            w.intersectCoherent(&rays[b], count, hs, found);
            int pending = 0;
            for (int k = 0; k < count; ++k) {
                if (!found[k]) continue;
                ++h;
                Ray& s = shadows[pending++];
                s.o = offsetRayOrigin(hs[k].p, hs[k].pError, hs[k].ng, toLight);
                s.d = toLight;
            }
            if (shadowPackets) {
                w.occludedCoherent(shadows, pending, occluded);
                for (int k = 0; k < pending; ++k)
                    dark += occluded[k];
            } else {
                for (int k = 0; k < pending; ++k)
                    dark += w.occluded(shadows[k]);
            }
        }
        *hits = h;
        *shadowed = dark;
    };
    // The Hydra delegate's World: meshes kept in a GeometryCache and placed once in its kept
    // scene, here at the identity, as a USD mesh without transform ops is (the glTF head's node
    // scales by 1.0000001); the moved row below has them away from it.
    GeometryCache cache;
    SceneDesc cachedScene = scene;
    for (size_t i = 0; i < cachedScene.meshes.size(); ++i)
        cachedScene.meshes[i].cacheSlot = uint64_t(i) + 1;
    for (InstanceDesc& inst : cachedScene.instances)
        inst.transform = Mat4(1);
    auto cachedWorld = std::make_unique<World>();
    WorldOptions cachedOptions;
    cachedOptions.cache = &cache;
    auto t0 = Clock::now();
    cachedWorld->build(cachedScene, cachedOptions, &err);
    const double firstBuild = since(t0);
    const WorldStats firstStats = cachedWorld->stats();
    const World& cached = *cachedWorld;
    double tBare = 1e30, tEngine = 1e30, tCached = 1e30, tBareCached = 1e30, tPackets = 1e30,
           tCameraPackets = 1e30;
    size_t hb = 0, he = 0, hc = 0, hbc = 0, hp = 0, hcp = 0, dark = 0, darkSingle = 0;
    const int reps = 5;
    std::vector<double> cachedRatios, packetGains, cameraPacketGains;
    for (int rep = 0; rep < reps; ++rep) {
        t0 = Clock::now();
        bare(world.embreeScenes(), &hb);
        const double bareNow = since(t0);
        tBare = std::min(tBare, bareNow);
        t0 = Clock::now();
        bare(cached.embreeScenes(), &hbc);
        tBareCached = std::min(tBareCached, since(t0));
        t0 = Clock::now();
        engine(world, &he);
        const double engineNow = since(t0);
        tEngine = std::min(tEngine, engineNow);
        t0 = Clock::now();
        enginePackets(world, true, &hp, &dark);
        tPackets = std::min(tPackets, since(t0));
        packetGains.push_back(bareNow / since(t0));
        t0 = Clock::now();
        enginePackets(world, false, &hcp, &darkSingle);
        tCameraPackets = std::min(tCameraPackets, since(t0));
        cameraPacketGains.push_back(bareNow / since(t0));
        t0 = Clock::now();
        engine(cached, &hc);
        const double cachedNow = since(t0);
        tCached = std::min(tCached, cachedNow);
        cachedRatios.push_back(cachedNow / engineNow);
    }
    // The machine's speed drifts between runs: the ratio of neighbouring runs, at the median.
    std::sort(cachedRatios.begin(), cachedRatios.end());
    const double cachedRatio = cachedRatios[cachedRatios.size() / 2];
    std::sort(packetGains.begin(), packetGains.end());
    const double packetGain = packetGains[packetGains.size() / 2];
    std::sort(cameraPacketGains.begin(), cameraPacketGains.end());
    const double cameraPacketGain = cameraPacketGains[cameraPacketGains.size() / 2];
    const double raysTotal = double(rays.size() + hb);
    std::printf("trace: head %zu triangles, %dx%d primary rays (%zu hits) + shadow rays, single "
                "thread, best of %d\n",
                world.stats().outputTriangles, n, n, he, reps);
    std::printf("  bare Embree loop : %.3f s  %.2f Mrays/s\n", tBare, raysTotal / tBare * 1e-6);
    std::printf("  engine           : %.3f s  %.2f Mrays/s\n", tEngine, raysTotal / tEngine * 1e-6);
    std::printf("  overhead ratio   : %.3fx (target <= 1.3x)\n", tEngine / tBare);
    std::printf(
        "  engine, packets  : %.3f s  %.2f Mrays/s  (%.2fx the bare single-ray loop's "
        "throughput, the median, target >= 1.2x: camera rays 16 at a time and their shadow rays "
        "together, as the renderer traces them)\n",
        tPackets, raysTotal / tPackets * 1e-6, packetGain);
    std::printf("  camera packets   : %.3f s  %.2f Mrays/s  (%.2fx the bare loop: the shadow rays "
                "one at a time)\n",
                tCameraPackets, raysTotal / tCameraPackets * 1e-6, cameraPacketGain);
    std::printf("  engine, cached   : %.3f s  %.2f Mrays/s  (%.3fx the engine, the median of "
                "runs side by side, target <= 1.03x: the Hydra delegate's World, meshes kept in "
                "a GeometryCache and placed once, in its kept scene)\n",
                tCached, raysTotal / tCached * 1e-6, cachedRatio);
    std::printf("  bare loop, cached: %.3f s  %.2f Mrays/s  (%.3fx the bare loop on the "
                "flattened World)\n",
                tBareCached, raysTotal / tBareCached * 1e-6, tBareCached / tBare);
    // A transform edit of every mesh, as a host moving the head: the cache reuses the refined
    // meshes, writes their world-space vertices again and refits their BVHs.
    cachedWorld.reset(); // the delegate releases the old World before it builds the new one
    for (InstanceDesc& inst : cachedScene.instances)
        inst.transform = glm::translate(Mat4(1), Vec3(0.01f, 0.02f, 0)) * inst.transform;
    World edited;
    t0 = Clock::now();
    edited.build(cachedScene, cachedOptions, &err);
    const double editBuild = since(t0);
    // Tracing the moved meshes: away from the identity, their hits are transformed.
    double tMoved = 1e30;
    std::vector<double> movedRatios;
    size_t hm = 0;
    for (int rep = 0; rep < reps; ++rep) {
        t0 = Clock::now();
        engine(world, &he);
        const double engineNow = since(t0);
        t0 = Clock::now();
        engine(edited, &hm);
        tMoved = std::min(tMoved, since(t0));
        movedRatios.push_back(since(t0) / engineNow);
    }
    std::sort(movedRatios.begin(), movedRatios.end());
    std::printf("  cached, moved    : %.3f s  %.2f Mrays/s  (%.3fx the engine, the median: the "
                "cached World after the transform edit, every mesh away from the identity)\n",
                tMoved, raysTotal / tMoved * 1e-6, movedRatios[movedRatios.size() / 2]);
    std::printf("  transform edit   : World build %.4f s (BVH %.4f s; %d meshes built, %d reused, "
                "%d refitted where they are placed) against the first build's %.4f s (BVH %.4f "
                "s; without a cache %.4f s)\n",
                editBuild, edited.stats().bvhSeconds, edited.stats().geometry.built,
                edited.stats().geometry.reused, edited.stats().geometry.placedRefit, firstBuild,
                firstStats.bvhSeconds, world.stats().bvhSeconds);
    if (hb != he) std::printf("  note: hit counts differ (bare %zu, engine %zu)\n", hb, he);
    if (hp != he) std::printf("  note: packets hit %zu, single rays %zu\n", hp, he);
    if (dark != darkSingle)
        std::printf("  note: %zu shadow rays occluded in packets, %zu one at a time\n", dark,
                    darkSingle);
    return 0;
}

template <int N> struct FarPrimvar {
    float v[N];
    void Clear(void* = nullptr) { std::fill(v, v + N, 0.0f); }
    void AddWithWeight(const FarPrimvar& s, float w) {
        for (int i = 0; i < N; ++i)
            v[i] += w * s.v[i];
    }
};

// Bare OpenSubdiv: the outputs of the engine's refinement (limit positions, limit normals and
// tangents, face-varying uvs, the triangles' indices) from the same welded topology, and
// nothing else: no validation, no per-corner arrays, no uv tangent frames.
size_t bareFarRefine(const MeshDesc& d, int level) {
    namespace Far = OpenSubdiv::Far;
    namespace Sdc = OpenSubdiv::Sdc;
    std::vector<int> remap;
    const std::vector<Vec3> welded = weldPositions(d.positions, &remap);
    std::vector<int> indices(d.faceVertexIndices.size());
    for (size_t c = 0; c < indices.size(); ++c)
        indices[c] = remap[d.faceVertexIndices[c]];
    Far::TopologyDescriptor desc;
    desc.numVertices = int(welded.size());
    desc.numFaces = int(d.faceVertexCounts.size());
    desc.numVertsPerFace = d.faceVertexCounts.data();
    desc.vertIndicesPerFace = indices.data();
    // The uvs, per input vertex: indexed by the unwelded corners.
    Far::TopologyDescriptor::FVarChannel uvChannel;
    uvChannel.numValues = int(d.uvs.size());
    uvChannel.valueIndices = d.faceVertexIndices.data();
    const bool uvs = d.uvs.size() == d.positions.size();
    if (uvs) {
        desc.numFVarChannels = 1;
        desc.fvarChannels = &uvChannel;
    }
    Sdc::Options opts;
    opts.SetVtxBoundaryInterpolation(Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
    opts.SetFVarLinearInterpolation(Sdc::Options::FVAR_LINEAR_CORNERS_PLUS1);
    using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
    std::unique_ptr<Far::TopologyRefiner> refiner(
        Factory::Create(desc, Factory::Options(Sdc::SCHEME_LOOP, opts)));
    if (!refiner) return 0;
    Far::TopologyRefiner::UniformOptions uo(level);
    uo.fullTopologyInLastLevel = true;
    refiner->RefineUniform(uo);
    std::vector<FarPrimvar<3>> verts(refiner->GetNumVerticesTotal());
    for (size_t i = 0; i < welded.size(); ++i)
        verts[i] = {{welded[i].x, welded[i].y, welded[i].z}};
    std::vector<FarPrimvar<2>> fv(uvs ? refiner->GetNumFVarValuesTotal(0) : 0);
    for (size_t i = 0; uvs && i < d.uvs.size(); ++i)
        fv[i] = {{d.uvs[i].x, d.uvs[i].y}};
    Far::PrimvarRefiner pr(*refiner);
    FarPrimvar<3>* src = verts.data();
    FarPrimvar<2>* fsrc = fv.data();
    for (int l = 1; l <= level; ++l) {
        FarPrimvar<3>* dst = src + refiner->GetLevel(l - 1).GetNumVertices();
        pr.Interpolate(l, src, dst);
        src = dst;
        if (uvs) {
            FarPrimvar<2>* fdst = fsrc + refiner->GetLevel(l - 1).GetNumFVarValues(0);
            pr.InterpolateFaceVarying(l, fsrc, fdst, 0);
            fsrc = fdst;
        }
    }
    const Far::TopologyLevel& last = refiner->GetLevel(level);
    const int n = last.GetNumVertices();
    std::vector<FarPrimvar<3>> limit(n), du(n), dv(n);
    pr.Limit(src, limit, du, dv);
    std::vector<Vec3> normals(n);
    for (int v = 0; v < n; ++v)
        normals[v] = safeNormalize(glm::cross(Vec3(du[v].v[0], du[v].v[1], du[v].v[2]),
                                              Vec3(dv[v].v[0], dv[v].v[1], dv[v].v[2])),
                                   Vec3(0));
    std::vector<FarPrimvar<2>> limitUv(uvs ? last.GetNumFVarValues(0) : 0);
    if (uvs) pr.LimitFaceVarying(fsrc, limitUv, 0);
    std::vector<uint32_t> triangles;
    triangles.reserve(size_t(last.GetNumFaces()) * 3);
    for (int f = 0; f < last.GetNumFaces(); ++f)
        for (int v : last.GetFaceVertices(f))
            triangles.push_back(uint32_t(v));
    return triangles.size() / 3;
}

int benchSubdiv(const Options& o) {
    SceneDesc scene;
    if (!loadHead(o, &scene)) return 0;
    // One allocation policy for every run: glibc otherwise raises its mmap threshold to the size
    // of each large block freed, so that a run's page faults depend on the runs before it.
    mallopt(M_MMAP_THRESHOLD, 128 * 1024);
    const int cores = int(std::thread::hardware_concurrency());
    std::printf(
        "subdiv: head, Loop scheme (after welding UV seams); the engine's refinement "
        "(buildTriMesh: per-face limit evaluation, on 1 thread and on all %d cores) against "
        "bare OpenSubdiv Far on the same topology (one thread: Far's uniform refinement is "
        "serial), best of 2; and a World build\n",
        cores);
    std::printf("  level  triangles   engine 1 thread s   engine %d threads s   bare Far s   "
                "1 thread/bare   all/bare (target <= 1.5)   peak bytes/tri (target <= 250)   BVH s "
                "per Mtri\n",
                cores);
    for (int level = 1; level <= 3; ++level) {
        SceneDesc s = scene;
        for (MeshDesc& m : s.meshes) {
            m.scheme = SubdivScheme::Loop;
            m.refineLevel = level;
        }
        double single = 1e30, all = 1e30, bare = 1e30, peakBytes = 0;
        size_t triangles = 0, bareTriangles = 0;
        bool perFace = true;
        // Refines every mesh, on `threads` threads; records the peak memory of the all-core run.
        auto engine = [&](int threads) {
            tbb::task_arena arena(threads);
            double seconds = 0;
            arena.execute([&] {
                malloc_trim(0); // memory freed by earlier runs would hide this run's peak
                resetPeakResident();
                const double before = double(residentBytes());
                const auto t0 = Clock::now();
                triangles = 0;
                std::vector<TriMesh> meshes;
                for (const MeshDesc& m : s.meshes) {
                    RefineStats st;
                    meshes.push_back(buildTriMesh(m, &st));
                    perFace = perFace && st.perFace;
                    triangles += meshes.back().triangleCount();
                }
                seconds = since(t0);
                if (threads == cores)
                    peakBytes = (double(peakResidentBytes()) - before) / double(triangles);
            });
            return seconds;
        };
        for (int rep = 0; rep < 2; ++rep) {
            // From the allocator state the engine's runs start from: memory that an earlier run
            // freed and the heap kept would spare this run its page faults.
            malloc_trim(0);
            auto t0 = Clock::now();
            bareTriangles = 0;
            for (const MeshDesc& m : s.meshes)
                bareTriangles += bareFarRefine(m, level);
            bare = std::min(bare, since(t0));
            single = std::min(single, engine(1));
            all = std::min(all, engine(cores));
        }
        World world;
        std::string err;
        world.build(s, WorldOptions(), &err);
        std::printf(
            "  %5d  %9zu   %17.3f   %18.3f   %10.3f   %13.2f   %24.2f   %30.0f   %14.3f%s%s\n",
            level, triangles, single, all, bare, single / bare, all / bare, peakBytes,
            world.stats().bvhSeconds / (world.stats().outputTriangles * 1e-6),
            bareTriangles == triangles ? "" : "  (bare triangle count differs)",
            perFace ? "" : "  (some meshes refined uniformly)");
    }
    return 0;
}

// The head with the maps the truth job makes (at 1024^2, cached in the temporary folder), the
// demo's lights and camera.
struct HeadSetup {
    SceneDesc scene;
    std::unique_ptr<World> world;
    CameraDesc camera;
    std::string mapsDir;
};
bool headWithMaps(const Options& o, HeadSetup* h) {
    if (o.head.empty() || !fs::exists(o.head)) {
        std::printf("skipped: the head scan is absent (%s)\n", o.head.c_str());
        return false;
    }
    TruthJob job;
    job.mesh = o.head;
    job.unitsPerMm = shippedHead().unitsPerMm;
    job.size = 1024;
    job.profileWalks = 200000;
    job.outputDir = (fs::temp_directory_path() / "dermis-bench-maps").string();
    const JobOutcome made = runTruthJob(job);
    if (!made.ok) {
        std::fprintf(stderr, "maps: %s\n", made.errors.empty() ? "failed" : made.errors[0].c_str());
        return false;
    }
    h->mapsDir = job.outputDir;
    const std::string err = loadGltf(job.outputDir + "/maps.gltf", GltfLoadOptions(), &h->scene);
    if (!err.empty()) {
        std::fprintf(stderr, "%s\n", err.c_str());
        return false;
    }
    addDemoLights(h->scene);
    std::string e;
    h->world = std::make_unique<World>();
    h->world->build(h->scene, WorldOptions(), &e);
    h->camera = demoCamera(1);
    return true;
}

int benchModes(const Options& o) {
    HeadSetup head;
    if (!headWithMaps(o, &head)) return 0;
    const SceneDesc& scene = head.scene;
    const World& world = *head.world;
    const CameraDesc& cd = head.camera;
    std::string e;
    RenderSettings rs;
    rs.width = rs.height = o.size;
    rs.samplesPerPixel = o.spp;
    std::printf("modes: head with generated maps, %dx%d, %d spp, %s threads\n", o.size, o.size,
                o.spp, "all");
    double times[3];
    const ShadingMode modes[3] = {ShadingMode::Wavelength, ShadingMode::NormalMap,
                                  ShadingMode::Geometry};
    for (int i = 0; i < 3; ++i) {
        rs.shading.mode = modes[i];
        Renderer warm(world, Camera(cd, 64, 64), rs); // texture cache warm-up
        warm.renderPass(1);
        double best = 1e30;
        for (int rep = 0; rep < 2; ++rep) {
            Renderer r(world, Camera(cd, rs.width, rs.height), rs);
            const auto t0 = Clock::now();
            r.renderAll([](int, int) {});
            best = std::min(best, since(t0));
            if (rep == 0 && std::getenv("DERMIS_BENCH_IMAGES"))
                writeAov(r.film(), Aov::Color,
                         std::string("bench-head-") + shadingModeName(modes[i]) + ".png");
        }
        times[i] = best;
        std::printf("  %-11s %.3f s\n", shadingModeName(modes[i]), best);
    }
    // A plain UsdPreviewSurface material on the same mesh: what a scene without skin pays.
    SceneDesc plainScene = scene;
    plainScene.materials.assign(1, MaterialDesc::fallback());
    for (MeshDesc& m : plainScene.meshes)
        m.material = 0;
    World plainWorld;
    plainWorld.build(plainScene, WorldOptions(), &e);
    double plain = 1e30;
    for (int rep = 0; rep < 2; ++rep) {
        Renderer r(plainWorld, Camera(cd, rs.width, rs.height), rs);
        const auto t0 = Clock::now();
        r.renderAll([](int, int) {});
        plain = std::min(plain, since(t0));
    }
    std::printf("  plain UsdPreviewSurface %.3f s\n", plain);
    std::printf("  wavelength / normal-map : %.3fx (target <= 1.10x)\n", times[0] / times[1]);
    std::printf("  normal-map / geometry   : %.3fx\n", times[1] / times[2]);
    std::printf("  plain / skin geometry   : %.3fx\n", plain / times[2]);
    return 0;
}

// Thread scaling: the head with maps in the wavelength mode, the same image on 1 thread, 2
// threads and every core, best of 2 runs each.
int benchThreads(const Options& o) {
    HeadSetup head;
    if (!headWithMaps(o, &head)) return 0;
    RenderSettings rs;
    rs.width = rs.height = o.size;
    rs.samplesPerPixel = o.spp;
    const int cores = int(std::thread::hardware_concurrency());
    std::printf("threads: head with maps, %dx%d, %d spp, wavelength; %d cores\n", o.size, o.size,
                o.spp, cores);
    std::vector<int> counts = {1, 2};
    if (cores > 2) counts.push_back(cores);
    double one = 0;
    for (int t : counts) {
        rs.threads = t;
        double best = 1e30;
        for (int rep = 0; rep < 2; ++rep) {
            Renderer r(*head.world, Camera(head.camera, rs.width, rs.height), rs);
            const auto t0 = Clock::now();
            r.renderAll([](int, int) {});
            best = std::min(best, since(t0));
        }
        if (t == 1) one = best;
        std::printf("  %2d thread(s): %.3f s, speed-up %.2fx%s\n", t, best, one / best,
                    t == 2 ? " (target >= 1.9x)" : "");
    }
    return 0;
}

// A frame split into tiles (the farm's tasks) against one process: the tasks' render time
// (each task's set-up passes included) summed over tasks, with the scene load and World build
// that each task also pays reported apart; and the merged tiles compared with the whole
// image bit for bit, every AOV.
int benchTiles(const Options& o, int tiles) {
    HeadSetup head;
    if (!headWithMaps(o, &head)) return 0;
    const std::string scenePath = head.mapsDir + "/maps.gltf";
    // What each task pays before it renders: the scene load and the World build.
    double loadBuild = 1e30;
    for (int rep = 0; rep < 2; ++rep) {
        const auto t0 = Clock::now();
        SceneDesc s;
        std::string e = loadGltf(scenePath, GltfLoadOptions(), &s);
        addDemoLights(s);
        World w;
        w.build(s, WorldOptions(), &e);
        loadBuild = std::min(loadBuild, since(t0));
    }
    std::printf("tiles: head with maps, %dx%d, %d spp, %d tiles, all cores, best of 2; load + "
                "World build %.3f s per task (%.2f s over the tasks)\n",
                o.size, o.size, o.spp, tiles, loadBuild, loadBuild * tiles);
    for (ShadingMode mode : {ShadingMode::Wavelength, ShadingMode::Hybrid}) {
        RenderSettings rs;
        rs.width = rs.height = o.size;
        rs.samplesPerPixel = o.spp;
        rs.shading.mode = mode;
        const Camera cam(head.camera, rs.width, rs.height);
        { // warm the texture cache
            RenderSettings warm = rs;
            warm.samplesPerPixel = 1;
            Renderer(*head.world, cam, warm).renderPass(1);
        }
        // Best of 2 of each, alternating, so that neither side has the warmer caches.
        double one = 1e30, oneSetup = 0, sum = 1e30, setups = 0;
        size_t differing = 0;
        const Aov aovs[] = {Aov::Color, Aov::Albedo, Aov::Normal, Aov::Depth, Aov::PrimId};
        for (int rep = 0; rep < 2; ++rep) {
            const auto t0 = Clock::now();
            Renderer whole(*head.world, cam, rs);
            whole.renderAll([](int, int) {});
            if (since(t0) < one) one = since(t0), oneSetup = whole.setupSeconds();
            double total = 0, setup = 0;
            differing = 0;
            for (int i = 0; i < tiles; ++i) {
                RenderSettings t = rs;
                t.crop = tileWindow(i, tiles, rs.width, rs.height);
                const auto t1 = Clock::now();
                Renderer task(*head.world, cam, t);
                task.renderAll([](int, int) {});
                total += since(t1);
                setup += task.setupSeconds();
                for (Aov a : aovs) {
                    const Image part = task.film().resolve(a), all = whole.film().resolve(a);
                    for (int y = 0; y < part.height; ++y)
                        differing += std::memcmp(part.at(0, y), all.at(t.crop.x0, t.crop.y0 + y),
                                                 sizeof(float) * part.width * part.channels) != 0;
                }
            }
            if (total < sum) sum = total, setups = setup;
        }
        std::printf("  %-10s one process %.3f s (set-up %.3f s); %d tiles summed %.3f s (set-up "
                    "%.3f s): overhead %+.1f%% (target <= 5%%), with each task's load + build "
                    "%+.1f%%; merged rows differing from the whole image: %zu of %d\n",
                    shadingModeName(mode), one, oneSetup, tiles, sum, setups, 100 * (sum / one - 1),
                    100 * ((sum + loadBuild * tiles) / one - 1), differing,
                    int(std::size(aovs)) * rs.height);
    }
    return 0;
}

// Throughput of every preprocessing stage at one map size, each run as its own
// dermis-preprocess process (so its peak memory is its own): bake of the head (or a sphere),
// synthesize --route convolution of a detail map, fuse of the result with the baked normals,
// and photometric on a generated capture (4 cross- and 4 parallel-polarised images of a
// Lambertian-plus-mirror sphere, half-float EXR).
struct StageRun {
    double seconds = 0, peakMb = 0;
    int status = -1;
};
StageRun runStage(const std::vector<std::string>& args) {
    StageRun r;
    std::vector<char*> argv;
    for (const std::string& a : args)
        argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    const auto t0 = Clock::now();
    const pid_t pid = fork();
    if (pid == 0) {
        if (FILE* null = std::fopen("/dev/null", "w")) dup2(fileno(null), STDOUT_FILENO);
        execv(argv[0], argv.data());
        _exit(127);
    }
    int status = 0;
    rusage u{};
    if (pid > 0 && wait4(pid, &status, 0, &u) == pid) {
        r.seconds = since(t0);
        r.peakMb = u.ru_maxrss / 1024.0;
        r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    return r;
}

int benchPreprocess(const Options& o) {
    const int n = o.size;
    const fs::path dir =
        fs::temp_directory_path() / ("dermis-bench-preprocess-" + std::to_string(n));
    fs::create_directories(dir);
    const std::string exe = DERMIS_PREPROCESS_EXE;
    std::printf("preprocess: %dx%d maps, each stage its own process (%s)\n", n, n, exe.c_str());
    // Inputs, made here: a capture (the detail normal map comes from the truth stage).
    {
        const Vec3 view(0, 0, 1);
        const char* roles[4] = {"c", "x", "y", "z"};
        fs::create_directories(dir / "capture");
        for (int polar = 0; polar < 2; ++polar)
            for (int p = 0; p < 4; ++p) {
                Image img(n, n, 3);
                for (int y = 0; y < n; ++y)
                    for (int x = 0; x < n; ++x) {
                        const float u = (x + 0.5f) / n * 2 - 1, v = 1 - (y + 0.5f) / n * 2;
                        const float r2 = u * u + v * v;
                        if (r2 >= 1) continue;
                        const Vec3 nn(u, v, std::sqrt(1 - r2));
                        auto pattern = [&](const Vec3& d) {
                            return p == 0 ? 1.0f : 0.5f * (1 + d[p - 1]);
                        };
                        // Lambertian under the pattern: rho (1/2 + n_i / 3) (or rho for P_c).
                        const float diffuse = 0.5f * (p == 0 ? 1.0f : 0.5f + nn[p - 1] / 3);
                        const Vec3 refl = 2 * glm::dot(nn, view) * nn - view;
                        const float spec = polar ? 0.05f * pattern(refl) : 0.0f;
                        img.setRgb(x, y, RGB(diffuse + spec));
                    }
                const std::string name = std::string(polar ? "parallel_" : "cross_") + roles[p];
                if (const std::string e =
                        writeImageAtomic((dir / "capture" / (name + ".exr")).string(), img, 16);
                    !e.empty()) {
                    std::fprintf(stderr, "%s\n", e.c_str());
                    return 1;
                }
            }
    }
    const std::string mesh = fs::exists(o.head) ? o.head : "";
    if (mesh.empty()) std::printf("  (the head scan is absent: bake is skipped)\n");
    struct Stage {
        const char* name;
        std::vector<std::string> args;
    };
    const std::string d = dir.string();
    std::vector<Stage> stages;
    if (!mesh.empty())
        stages.push_back({"truth",
                          {exe, "truth", "--mesh", mesh, "--units-per-mm",
                           std::to_string(shippedHead().unitsPerMm), "--size", std::to_string(n),
                           "-o", d + "/truth", "--force"}});
    if (!mesh.empty())
        stages.push_back({"bake",
                          {exe, "bake", "--mesh", mesh, "--size", std::to_string(n), "-o",
                           d + "/bake", "--force"}});
    if (!mesh.empty())
        stages.push_back({"synthesize",
                          {exe, "synthesize", "--normal", d + "/truth/normal_specular.exr",
                           "--texel-mm", "0.14", "-o", d + "/synth", "--force"}});
    if (!mesh.empty())
        stages.push_back({"fuse",
                          {exe, "fuse", "--measured", d + "/synth/normal_r.exr", "--mesh-normals",
                           d + "/bake/normal_mesh.exr", "--charts", d + "/bake/charts.exr",
                           "--sigma", "16", "-o", d + "/fused_r.exr", "--force"}});
    stages.push_back(
        {"photometric",
         {exe, "photometric", "--input", d + "/capture", "-o", d + "/photometric", "--force"}});
    const double mpix = double(n) * n * 1e-6;
    std::printf("  %-12s %9s %10s %12s\n", "stage", "seconds", "Mpixel/s", "peak RSS MB");
    int failures = 0;
    for (const Stage& st : stages) {
        const StageRun r = runStage(st.args);
        if (r.status != 0) {
            std::printf("  %-12s FAILED (exit %d)\n", st.name, r.status);
            ++failures;
            continue;
        }
        std::printf("  %-12s %9.2f %10.2f %12.0f\n", st.name, r.seconds, mpix / r.seconds,
                    r.peakMb);
    }
    std::printf("  (fuse pairs the synthesized red map with the baked mesh normals: a "
                "throughput figure, not a meaningful fusion)\n");
    std::error_code ec;
    fs::remove_all(dir, ec);
    return failures ? 1 : 0;
}

// Cost of one normal-map look-up: OIIO TextureSystem (3 channels), the float pyramid of the
// whole set (the engine's look-up before the compact set) and the compact set (stereographic,
// 32 bits a normal) that renders use, on the head's generated maps; and how far the compact
// set's directions are from the float pyramid's.
int benchTexture(const Options& o) {
    HeadSetup head;
    if (!headWithMaps(o, &head)) return 0;
    // The skin material's set, as prepareMaterial packs it: specular, then red, green, blue.
    std::vector<TextureRef> refs;
    for (const MaterialDesc& m : head.scene.materials) {
        if (m.type != MaterialType::Skin || !m.diffuseNormal[0].present()) continue;
        for (const NormalInput* in :
             {&m.specularNormal, &m.diffuseNormal[0], &m.diffuseNormal[1], &m.diffuseNormal[2]})
            if (in->present()) refs.push_back(head.scene.textures[in->texture]);
        break;
    }
    if (refs.size() < 3) {
        std::fprintf(stderr, "texture: the head's maps have no wavelength-dependent set\n");
        return 1;
    }
    TextureStore store;
    const TextureHandle oiioMap = store.add(refs[0]);
    std::vector<Image> maps(refs.size());
    for (size_t i = 0; i < refs.size(); ++i)
        if (!readDataMap(refs[i], &maps[i]) || maps[i].width != maps[0].width ||
            maps[i].height != maps[0].height) {
            std::fprintf(stderr, "texture: cannot read '%s' as a map of the set\n",
                         refs[i].path.c_str());
            return 1;
        }
    const int nm = int(maps.size()), w = maps[0].width, h = maps[0].height;
    Image base(w, h, 3 * nm);
    for (int m = 0; m < nm; ++m)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                for (int c = 0; c < 3; ++c)
                    base.at(x, y)[3 * m + c] = maps[m].at(x, y)[c];
    CompactNormalSet compact(w, h, nm, refs[0].wrapS, refs[0].wrapT);
    for (int m = 0; m < nm; ++m)
        compact.setNormal(m, maps[m]);
    maps.clear();
    const PackedTexture floats(std::move(base), refs[0].wrapS, refs[0].wrapT);

    const int n = 2000000;
    auto stAt = [](int i) {
        float s = i * 0.618034f, t = i * 0.7548777f;
        return Vec2(s - std::floor(s), t - std::floor(t));
    };
    const float width = 0.001f; // about a texel of the finest level
    double acc = 0;
    auto timed = [&](auto&& lookup) {
        const auto t0 = Clock::now();
        for (int i = 0; i < n; ++i)
            acc += lookup(stAt(i));
        return since(t0) / n * 1e9;
    };
    const double oiio = timed([&](Vec2 st) { return store.lookup(oiioMap, st, width).x; });
    float f[12];
    Vec3 v[4];
    // Best of two, alternating, so that neither pays for a cold cache or a busy core alone.
    double floatOne = 1e30, floatAll = 1e30, compactOne = 1e30, compactAll = 1e30;
    for (int round = 0; round < 2; ++round) {
        floatOne = std::min(floatOne, timed([&](Vec2 st) {
                                floats.lookup(st, width, 0, 3, f);
                                return f[0];
                            }));
        compactOne = std::min(compactOne, timed([&](Vec2 st) {
                                  compact.lookup(st, width, 0, 1, v);
                                  return v[0].x;
                              }));
        floatAll = std::min(floatAll, timed([&](Vec2 st) {
                                floats.lookup(st, width, 0, 3 * nm, f);
                                return f[3 * nm - 1];
                            }));
        compactAll = std::min(compactAll, timed([&](Vec2 st) {
                                  compact.lookup(st, width, 0, nm, v);
                                  return v[nm - 1].z;
                              }));
    }

    // Directions: each texel of each level as encoded, then look-ups of both at the finest
    // level and across levels (the float look-up blends the texels' vectors, the compact one
    // their directions).
    double texelMax = 0;
    for (const Image& level : floats.levels())
        for (int y = 0; y < level.height; ++y)
            for (int x = 0; x < level.width; ++x)
                for (int m = 0; m < nm; ++m) {
                    const float* p = level.at(x, y) + 3 * m;
                    const Vec3 exact(p[0], p[1], p[2]);
                    if (glm::length(exact) > 1e-6f)
                        texelMax = std::max(
                            texelMax, double(angleDeg(exact, decodeNormal(encodeNormal(exact)))));
                }
    struct AngleSummary {
        double mean = 0, p999 = 0, max = 0;
    };
    auto lookupError = [&](float lookupWidth) {
        std::vector<double> e;
        for (int i = 0; i < 200000; ++i) {
            floats.lookup(stAt(i), lookupWidth, 0, 3 * nm, f);
            compact.lookup(stAt(i), lookupWidth, 0, nm, v);
            for (int m = 0; m < nm; ++m)
                e.push_back(angleDeg(Vec3(f[3 * m], f[3 * m + 1], f[3 * m + 2]), v[m]));
        }
        AngleSummary a;
        for (double x : e)
            a.mean += x / double(e.size());
        std::sort(e.begin(), e.end());
        a.p999 = e[e.size() * 999 / 1000];
        a.max = e.back();
        return a;
    };
    const AngleSummary fine = lookupError(0), coarse = lookupError(5.5f / float(std::max(w, h)));

    std::printf("texture: %dx%d set of %d normal maps, random st, single thread (checksum %.1f)\n",
                w, h, nm, acc);
    std::printf("  %-34s %9s %9s\n", "look-up", "1 map", "all maps");
    std::printf("  %-34s %7.1f ns %9s\n", "OIIO TextureSystem (3 channels)", oiio, "");
    std::printf("  %-34s %7.1f ns %7.1f ns\n", "float pyramid (12 floats a texel)", floatOne,
                floatAll);
    std::printf("  %-34s %7.1f ns %7.1f ns\n", "compact set (32 bits a normal)", compactOne,
                compactAll);
    std::printf("  compact / float time: %.2fx (1 map), %.2fx (all maps) (target <= 1)\n",
                compactOne / floatOne, compactAll / floatAll);
    std::printf("  memory: float %.1f MB, compact %.1f MB: %.2fx less (target >= 3)\n",
                floats.bytes() / 1e6, compact.bytes() / 1e6,
                double(floats.bytes()) / double(compact.bytes()));
    std::printf("  angle from the float pyramid, degrees: every texel of every level encoded: "
                "max %.5f (target < 0.01)\n",
                texelMax);
    std::printf("    look-ups at the finest level: mean %.5f, 99.9%% below %.5f, max %.5f\n",
                fine.mean, fine.p999, fine.max);
    std::printf("    look-ups 5.5 texels wide (trilinear; the compact set blends directions, the "
                "float one vectors): mean %.5f, 99.9%% below %.5f, max %.3f\n",
                coarse.mean, coarse.p999, coarse.max);
    return 0;
}

} // namespace

// The hybrid mode's walk-profile table (render/walk_profile.h), simulated and written as C++
// source; prints how it differs from the committed one and what it says of the default skin.
int benchWalkTable(const std::string& output, int walks, int slabWalks, uint64_t seed) {
    const Clock::time_point t0 = Clock::now();
    const WalkTable table = simulateWalkTable(walks, slabWalks, seed);
    const double seconds = since(t0);
    const WalkTable& committed = committedWalkTable();
    auto largest = [](const std::vector<float>& a, const std::vector<float>& b) {
        float d = 0;
        for (size_t k = 0; k < a.size() && k < b.size(); ++k)
            d = std::max(d, std::abs(a[k] - b[k]));
        return double(d);
    };
    std::printf("walk-table: %d walks and %d per slab (seed %llu) in %.1f s; largest difference "
                "from the committed table (%d walks, %d per slab): fraction within %.2e, slab "
                "transmittance %.2e\n",
                walks, slabWalks, (unsigned long long)seed, seconds, committed.walks,
                committed.slabWalks, largest(table.within, committed.within),
                largest(table.slabTransmittance, committed.slabTransmittance));
    MaterialDesc skin = MaterialDesc::defaultSkin();
    skin.scattering.unitsPerMm = 1;
    const RGB albedo(0.63f, 0.42f, 0.34f);
    const RGB walk =
        RGB(1) - WalkProfile(mediumFromMaterial(skin.scattering, albedo), table).fractionWithin(2);
    const RGB dipole =
        RGB(1) - DipoleProfile(dipoleMediumFromMaterial(skin, albedo)).fractionWithin(2);
    std::printf("default skin (albedo 0.63 0.42 0.34): light leaving beyond 2 mm, walk %.3f %.3f "
                "%.3f, dipole %.3f %.3f %.3f\n",
                walk.x, walk.y, walk.z, dipole.x, dipole.y, dipole.z);
    const WalkProfile profile(mediumFromMaterial(skin.scattering, albedo), table);
    for (float mm : {1.0f, 2.0f, 4.0f}) {
        const RGB t = profile.slabTransmittance(mm), r = profile.slabReflectance(mm);
        std::printf("  a %.0f mm slab of it: transmittance %.3f %.3f %.3f, reflectance %.3f %.3f "
                    "%.3f\n",
                    mm, t.x, t.y, t.z, r.x, r.y, r.z);
    }
    if (output.empty()) return 0;
    const std::string source = walkTableSource(table);
    const std::string err = writeFileAtomic(output, [&](const std::string& tmp) -> std::string {
        FILE* f = std::fopen(tmp.c_str(), "w");
        if (!f) return "walk-table: cannot write '" + tmp + "'";
        const bool ok = std::fwrite(source.data(), 1, source.size(), f) == source.size();
        return std::fclose(f) == 0 && ok ? "" : "walk-table: cannot write '" + tmp + "'";
    });
    if (!err.empty()) {
        std::fprintf(stderr, "dermis-bench: %s\n", err.c_str());
        return 1;
    }
    std::printf("wrote %s\n", output.c_str());
    return 0;
}

int main(int argc, char** argv) {
    setLogSink([](LogLevel l, const std::string& m) {
        if (l >= LogLevel::Warning) std::fprintf(stderr, "dermis: %s\n", m.c_str());
    });
    CLI::App app("dermis-bench: figures for the engine, compared as ratios within one run.",
                 "dermis-bench");
    cli::configure(app, "dermis-bench");
    app.require_subcommand(1);
    Options o;
    auto common = [&o](CLI::App* c, bool sized) {
        c->add_option("--head", o.head, "the head scan (default: the shipped one)");
        if (sized) {
            c->add_option("--size", o.size, "image or map size")->check(CLI::Range(8, 16384));
            c->add_option("--spp", o.spp, "samples per pixel")->check(CLI::Range(1, 1 << 20));
        }
        return c;
    };
    common(app.add_subcommand("trace", "engine tracing against a bare Embree loop"), true)
        ->add_option("--refine-level", o.refineLevel, "refine the head (Loop) to this level")
        ->check(CLI::Range(0, 4));
    common(app.add_subcommand("subdiv", "refinement and BVH build per million triangles"), false);
    common(app.add_subcommand("modes", "shading modes at equal spp"), true);
    common(app.add_subcommand("threads", "thread scaling: 1, 2 and all cores"), true);
    common(app.add_subcommand("texture", "cost of one normal-map look-up"), false);
    int tileCount = 16;
    common(app.add_subcommand("tiles", "a frame in tiles (the farm's tasks) against one process"),
           true)
        ->add_option("--tiles", tileCount, "tiles")
        ->check(CLI::Range(1, 4096));
    common(app.add_subcommand("preprocess", "every preprocessing stage on N^2 maps"), true);
    std::string tableOutput;
    int tableWalks = 4000000, tableSlabWalks = 100000;
    uint64_t tableSeed = 1;
    CLI::App* walkTable = app.add_subcommand(
        "walk-table",
        "simulate the hybrid mode's walk-profile table (render/walk_profile_table.inc)");
    walkTable->add_option("-o,--output", tableOutput, "write the table's source there");
    walkTable->add_option("--walks", tableWalks, "walks simulated")
        ->check(CLI::Range(1000, 1 << 30));
    walkTable->add_option("--slab-walks", tableSlabWalks, "walks simulated per slab thickness")
        ->check(CLI::Range(1000, 1 << 30));
    walkTable->add_option("--seed", tableSeed, "random seed");
    bench::StudyOptions so;
    CLI::App* study = app.add_subcommand(
        "study", "skin methods against the random walk on the displaced head: error against "
                 "time per view, images, error maps, plots, summary.md and summary.json");
    study->add_option("-o,--output", so.outputDir, "output folder");
    study->add_option("--truth", so.truthDir, "truth asset folder (default OUTPUT/truth)");
    study->add_flag("--quick", so.quick, "the CI setting: small, physical assertions only");
    study->add_option("--threads", so.threads, "worker threads (0: all cores)")
        ->check(CLI::Range(0, 4096));
    study
        ->add_option("--ref-spp", so.referenceSpp,
                     "reference samples per half (default: grown until it is good enough)")
        ->check(CLI::Range(1, 1 << 20));
    study->add_option("--ref-cap", so.referenceCap, "seconds per view the reference may take")
        ->check(CLI::PositiveNumber);
    study->add_option("--views", so.views, "views to run (default: all)")
        ->delimiter(',')
        ->check(CLI::IsMember({"closeup", "face", "backlit"}));
    study->add_option("--methods", so.methods, "contestants to run (default: all)")
        ->delimiter(',')
        ->check(CLI::IsMember({"wavelength", "wavelength-sim", "normal-map", "geometry", "hybrid",
                               "sss-dipole", "sss-randomwalk"}));
    study->add_flag("--reuse-reference", so.reuseReference,
                    "reuse each view's reference from an earlier run into OUTPUT when its truth, "
                    "view and budget are unchanged");
    if (const int status = cli::parse(app, argc, argv); status >= 0) return status;
    auto defaults = [&o](int size, int spp) {
        if (o.size == 0) o.size = size;
        if (o.spp == 0) o.spp = spp;
    };
    if (app.got_subcommand("walk-table"))
        return benchWalkTable(tableOutput, tableWalks, tableSlabWalks, tableSeed);
    if (app.got_subcommand("trace")) return defaults(1024, 1), benchTrace(o);
    if (app.got_subcommand("subdiv")) return benchSubdiv(o);
    if (app.got_subcommand("texture")) return benchTexture(o);
    if (app.got_subcommand("preprocess")) return defaults(4096, 1), benchPreprocess(o);
    if (app.got_subcommand("modes")) return defaults(512, 8), benchModes(o);
    if (app.got_subcommand("threads")) return defaults(256, 16), benchThreads(o);
    if (app.got_subcommand("tiles")) return defaults(1024, 8), benchTiles(o, tileCount);
    return bench::runStudy(so);
}
