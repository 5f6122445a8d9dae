#include "study.h"

#include "apps/head_asset.h"
#include "apps/head_demo.h"

#include "core/log.h"
#include "core/metrics.h"
#include "core/plot.h"
#include "preprocess/truth.h"
#include "render/framing.h"
#include "render/gltf_loader.h"
#include "render/output.h"
#include "render/renderer.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

namespace dermis::bench {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

namespace {

double since(Clock::time_point t) {
    return std::chrono::duration<double>(Clock::now() - t).count();
}

// ---------------------------------------------------------------------------------------------
// Views

struct View {
    std::string name, title;
    CameraDesc camera;
    int width = 256, height = 256;
    std::vector<LightDesc> lights;
    double pixelMm = 0;           // footprint of a pixel at the aim point
    float dipoleSpacingMm = 0.5f; // the dipole's irradiance samples near what the view sees
};

LightDesc distant(const Vec3& towardsLight, float irradiance, float angle, const RGB& color) {
    LightDesc l;
    l.type = LightType::Distant;
    l.transform = lookAt(Vec3(0), -glm::normalize(towardsLight), Vec3(0, 1, 0));
    l.intensity = irradiance;
    l.normalize = true;
    l.angleDegrees = angle;
    l.color = color;
    return l;
}

LightDesc dome(float radiance) {
    LightDesc l;
    l.type = LightType::Dome;
    l.intensity = radiance;
    l.visibleToCamera = false;
    return l;
}

// The point a ray meets on the smooth head, and the normal there.
bool aim(const World& head, const Vec3& from, const Vec3& towards, SurfaceHit* hit) {
    Ray r;
    r.o = from;
    r.d = glm::normalize(towards - from);
    return head.intersect(r, hit);
}

// A camera `distance` from `at` along `dir`, looking at it, whose pixel spans `pixelMm` there.
CameraDesc cameraAt(const Vec3& at, const Vec3& dir, float distance, int height, float pixelMm,
                    float unitsPerMm) {
    CameraDesc c;
    c.cameraToWorld = lookAt(at + distance * glm::normalize(dir), at, Vec3(0, 1, 0));
    const float field = pixelMm * unitsPerMm * float(height);
    c.verticalFovDegrees = 2 * std::atan(0.5f * field / distance) * 180 / kPi;
    return c;
}

std::vector<View> studyViews(const World& head, float unitsPerMm, bool quick) {
    std::vector<View> views;
    // Sizes: the close-up's 0.09 mm pixels over 11.5 mm; the others smaller (their reference
    // costs as much per pixel, and a face needs fewer to be judged).
    const int s = quick ? 48 : 128, small = quick ? 48 : 96;
    // Close-up of the cheek beside the nose: a pixel of at most 0.1 mm, a raking key light and a
    // dome.
    {
        View v;
        v.name = "closeup";
        v.title = "cheek and nose, 0.09 mm pixels, raking key light and dome";
        v.width = v.height = s;
        SurfaceHit hit;
        const Vec3 target(-0.55f, 0.95f, 2.0f);
        if (aim(head, target + Vec3(-0.6f, 0.1f, 5.0f), target, &hit)) {
            const Vec3 n = glm::dot(hit.ns, hit.ng) >= 0 ? hit.ns : -hit.ns;
            const float pixelMm = quick ? 0.3f : 0.09f;
            v.camera = cameraAt(hit.p, glm::normalize(n + Vec3(0.15f, 0.05f, 0.35f)),
                                40 * unitsPerMm, v.height, pixelMm, unitsPerMm);
            v.pixelMm = pixelMm;
            v.dipoleSpacingMm = quick ? 1.0f : 0.3f;
            // Raking: 75 degrees from the surface normal, from the side away from the nose (the
            // cheek's side; cross(n, up) points out of the face there, n facing -x and +z).
            const Vec3 side = glm::normalize(glm::cross(n, Vec3(0, 1, 0)));
            const Vec3 key = glm::normalize(0.26f * n + 0.97f * side + Vec3(0, 0.15f, 0));
            v.lights = {distant(key, 3.0f, 2.0f, RGB(1.0f, 0.97f, 0.92f)), dome(0.15f)};
            views.push_back(v);
        }
    }
    // The full face under soft studio light: a large soft key from the front-left and a dome.
    {
        View v;
        v.name = "face";
        v.title = "full face, soft studio light";
        v.width = v.height = small;
        v.camera = demoCamera(1);
        v.pixelMm = 0; // set below from the camera
        const float distance = glm::length(Vec3(-3.6f, 1.9f, 8.4f) - Vec3(0.05f, 1.0f, 1.3f));
        v.pixelMm = 2 * distance * std::tan(0.5f * v.camera.verticalFovDegrees * kPi / 180) /
                    v.height / unitsPerMm;
        v.lights = {distant(Vec3(-0.6f, 0.5f, 0.7f), 2.0f, 30.0f, RGB(1.0f, 0.97f, 0.93f)),
                    dome(0.25f)};
        views.push_back(v);
    }
    // A back-lit ear: light from behind the head, through the ear towards the camera, where a
    // normal-map technique has no transport to offer.
    {
        View v;
        v.name = "backlit";
        v.title = "ear lit from behind";
        v.width = v.height = small;
        SurfaceHit hit;
        const Vec3 ear(1.75f, 1.2f, -0.35f);
        if (aim(head, ear + Vec3(4, 0.2f, 1.2f), ear, &hit)) {
            const Vec3 dir = glm::normalize(Vec3(1, 0.05f, 0.3f));
            const float pixelMm = quick ? 1.2f : 0.3f;
            v.camera = cameraAt(hit.p, dir, 180 * unitsPerMm, v.height, pixelMm, unitsPerMm);
            v.pixelMm = pixelMm;
            v.lights = {distant(Vec3(-0.35f, 0.25f, -1.0f), 4.0f, 3.0f, RGB(1.0f, 0.95f, 0.88f)),
                        dome(0.05f)};
            views.push_back(v);
        }
    }
    return views;
}

// ---------------------------------------------------------------------------------------------
// Methods and their curves

enum class SceneKind { Truth, Maps, MapsSimulated };

struct Method {
    std::string id, label;
    SceneKind scene;
    ShadingMode mode;
    int maxSpp;
    RGB color;
};

struct Step {
    int spp = 0;
    double seconds = 0;
    double relMse = 0, relMseDebiased = 0, displayRelMse = 0;
    RGB band{0};
    Image image;
};

struct Curve {
    const Method* method = nullptr;
    std::vector<Step> steps;
    PathCounters counters;
    double setupSeconds = 0; // of the last render's Renderer (the dipole's pass)
    std::string setupReport; // Renderer::setupReport: the caches' samples and seconds
};

// Time at which a log-log curve first reaches `target` (interpolated), or -1.
double timeToReach(const Curve& c, double target) {
    for (size_t i = 0; i < c.steps.size(); ++i) {
        const Step& s = c.steps[i];
        if (s.relMse > target) continue;
        if (i == 0) return s.seconds;
        const Step& p = c.steps[i - 1];
        if (!(p.relMse > s.relMse)) return s.seconds;
        const double f = std::log(p.relMse / target) / std::log(p.relMse / s.relMse);
        return std::exp(std::log(p.seconds) + f * (std::log(s.seconds) - std::log(p.seconds)));
    }
    return -1;
}

// On the front of error against time: no other method has a step with both a lower error
// than this method's floor (its last step) and a lower time than that step's.
bool onParetoFront(const Curve& c, const std::vector<Curve>& all) {
    const Step& last = c.steps.back();
    for (const Curve& o : all)
        if (&o != &c)
            for (const Step& s : o.steps)
                if (s.relMse < last.relMse && s.seconds < last.seconds) return false;
    return true;
}

// The time an unbiased method's curve reaches `target`, extrapolated past its last step with
// error proportional to 1 / time (its variance falls as 1 / samples).
double timeToReachUnbiased(const Curve& c, double target) {
    const double t = timeToReach(c, target);
    if (t >= 0 || c.steps.empty()) return t;
    const Step& last = c.steps.back();
    return last.seconds * last.relMse / target;
}

// The last step whose time is within `budget` (the first if none is).
const Step& stepAtTime(const Curve& c, double budget) {
    const Step* best = &c.steps.front();
    for (const Step& s : c.steps)
        if (s.seconds <= budget * 1.05) best = &s;
    return *best;
}

struct Reference {
    Image a, b, mean;
    std::vector<uint8_t> mask;
    int sppPerHalf = 0, rounds = 0;
    double seconds = 0, noise = 0;
    Image band;
    RGB bandEnergy{0};
    PathCounters counters;
};

// The pixels whose whole 3x3 neighbourhood sees the head: skin, without the silhouette (a
// pixel there mixes head and background, whose variance says nothing of the skin).
std::vector<uint8_t> maskOf(const Film& film) {
    const Image ids = film.resolve(Aov::PrimId);
    const int w = ids.width, h = ids.height;
    std::vector<uint8_t> m(size_t(w) * h, 0);
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            bool all = true;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx)
                    all = all && ids.at(x + dx, y + dy)[0] >= 0;
            m[size_t(y) * w + x] = all;
        }
    return m;
}

bool allFinite(const Image& img) {
    for (float v : img.pixels)
        if (!std::isfinite(v)) return false;
    return true;
}

void score(Step& s, const Reference& ref, const Image& refDisplay) {
    s.relMse = relMse(s.image, ref.mean, ref.mask);
    s.relMseDebiased = relMseAgainstHalves(s.image, ref.a, ref.b, ref.mask);
    s.displayRelMse = relMse(toDisplayImage(s.image), refDisplay, ref.mask);
    s.band = relativeBandError(bandPass(s.image, ref.mask, 1, 4), ref.band, ref.mask);
}

std::string timeCell(double t) {
    return t < 0 ? std::string("not reached") : fmt("%.2f s", t);
}

// ---------------------------------------------------------------------------------------------

struct Scenes {
    SceneDesc truth, maps, mapsSim;
    bool haveSim = false;
};

std::string loadScenes(const std::string& truthDir, Scenes* s) {
    auto load = [](const std::string& path, SceneDesc* out) {
        return loadGltf(path, GltfLoadOptions(), out);
    };
    if (std::string e = load(truthDir + "/truth.gltf", &s->truth); !e.empty()) return e;
    if (std::string e = load(truthDir + "/maps.gltf", &s->maps); !e.empty()) return e;
    s->haveSim = fs::exists(truthDir + "/maps-sim.gltf");
    if (s->haveSim)
        if (std::string e = load(truthDir + "/maps-sim.gltf", &s->mapsSim); !e.empty()) return e;
    return {};
}

// A scene with the view's lights, its meshes kept between views by `cache`.
std::unique_ptr<World> buildWorld(const SceneDesc& scene, const View& v, GeometryCache* cache,
                                  uint64_t slotBase, std::string* error) {
    SceneDesc s = scene;
    s.lights = v.lights;
    for (size_t i = 0; i < s.meshes.size(); ++i) {
        s.meshes[i].cacheSlot = slotBase + i + 1;
        s.meshes[i].cacheVersion = 1;
    }
    WorldOptions o;
    o.cache = cache;
    auto w = std::make_unique<World>();
    if (!w->build(s, o, error)) return nullptr;
    return w;
}

struct ViewResult {
    View view;
    Reference ref;
    std::vector<Curve> curves;
    double truthBuildSeconds = 0, mapsBuildSeconds = 0;
    size_t truthTriangles = 0;
    bool referenceGood = false;
    std::string note;
};

// Renders `m` progressively (1, 2, 4 ... maxSpp), keeping each step's image.
Curve runMethod(const Method& m, const World& world, const View& v, int threads,
                float dipoleSpacingMm) {
    Curve c;
    c.method = &m;
    RenderSettings rs;
    rs.width = v.width;
    rs.height = v.height;
    rs.threads = threads;
    rs.samplesPerPixel = m.maxSpp;
    rs.seed = 7; // independent of the reference's seeds
    rs.shading.mode = m.mode;
    rs.dipole.sampleSpacingMm = dipoleSpacingMm;
    rs.dipole.farSpacingFactor = 10;
    const auto t0 = Clock::now();
    Renderer r(world, Camera(v.camera, v.width, v.height), rs);
    c.setupSeconds = since(t0);
    c.setupReport = r.setupReport();
    for (int spp = 1; spp <= m.maxSpp; spp *= 2) {
        r.renderPass(spp - r.film().samplesPerPixel());
        Step s;
        s.spp = spp;
        s.seconds = since(t0);
        s.image = r.film().resolve(Aov::Color);
        c.steps.push_back(std::move(s));
    }
    c.counters = r.counters();
    return c;
}

void finishReference(Reference* ref);

// Renders (more of) the reference: two independent halves of `sppPerHalf` samples each.
void renderReference(const World& truth, const View& v, int sppPerHalf, int threads,
                     Reference* ref) {
    const auto t0 = Clock::now();
    Image halves[2];
    // Each round draws new samples: its own seeds (the same seed would repeat the samples).
    const uint64_t round = uint64_t(ref->rounds++);
    for (int h = 0; h < 2; ++h) {
        RenderSettings rs;
        rs.width = v.width;
        rs.height = v.height;
        rs.threads = threads;
        rs.samplesPerPixel = sppPerHalf;
        rs.seed = (h == 0 ? 1000 : 2000) + 17 * round;
        rs.shading.mode = ShadingMode::SssRandomWalk;
        Renderer r(truth, Camera(v.camera, v.width, v.height), rs);
        r.renderAll([](int, int) {});
        halves[h] = r.film().resolve(Aov::Color);
        if (h == 0) ref->mask = maskOf(r.film());
        ref->counters += r.counters();
    }
    ref->seconds += since(t0);
    // Merge with what there was, weighted by samples: the halves stay independent.
    if (ref->sppPerHalf > 0) {
        const float wOld = float(ref->sppPerHalf) / float(ref->sppPerHalf + sppPerHalf);
        for (size_t i = 0; i < halves[0].pixels.size(); ++i) {
            ref->a.pixels[i] = wOld * ref->a.pixels[i] + (1 - wOld) * halves[0].pixels[i];
            ref->b.pixels[i] = wOld * ref->b.pixels[i] + (1 - wOld) * halves[1].pixels[i];
        }
    } else {
        ref->a = halves[0];
        ref->b = halves[1];
    }
    ref->sppPerHalf += sppPerHalf;
    finishReference(ref);
}

// The reference's cache in a view's folder: its halves, mask and figures, with the key of what
// they depend on.
json referenceKey(const View& v, const std::string& truthDir, int spp, double cap, bool quick) {
    json k;
    k["view"] = v.name;
    k["size"] = {v.width, v.height};
    std::vector<float> camera;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            camera.push_back(v.camera.cameraToWorld[c][r]);
    camera.push_back(v.camera.verticalFovDegrees);
    k["camera"] = camera;
    for (const LightDesc& l : v.lights) {
        std::vector<float> t;
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 4; ++r)
                t.push_back(l.transform[c][r]);
        k["lights"].push_back(
            {int(l.type), l.intensity, l.angleDegrees, {l.color.x, l.color.y, l.color.z}, t});
    }
    std::error_code ec;
    const fs::path truth = fs::path(truthDir) / "truth.gltf";
    k["truth"] = {uintmax_t(fs::file_size(truth, ec)),
                  int64_t(fs::last_write_time(truth, ec).time_since_epoch().count())};
    k["budget"] = {spp, cap, quick};
    return k;
}

void saveReference(const std::string& vdir, const json& key, const Reference& ref) {
    fs::create_directories(vdir);
    Image mask(ref.a.width, ref.a.height, 1);
    for (size_t i = 0; i < ref.mask.size(); ++i)
        mask.pixels[i] = ref.mask[i];
    for (const auto& [name, img] :
         {std::pair<const char*, const Image*>{"a", &ref.a}, {"b", &ref.b}, {"mask", &mask}})
        if (std::string e = writeImageAtomic(vdir + "/reference-" + name + ".exr", *img);
            !e.empty())
            std::fprintf(stderr, "study: %s\n", e.c_str());
    std::ofstream(vdir + "/reference.json") << json{{"key", key},
                                                    {"spp_per_half", ref.sppPerHalf},
                                                    {"rounds", ref.rounds},
                                                    {"seconds", ref.seconds}}
                                                   .dump(1)
                                            << "\n";
}

// True when the cache holds the reference of `key`; a cache of another key, or a broken one,
// is ignored (and overwritten by this run).
bool loadReference(const std::string& vdir, const json& key, Reference* ref) {
    std::ifstream f(vdir + "/reference.json");
    if (!f) return false;
    const json j = json::parse(f, nullptr, false);
    if (j.is_discarded() || !j.contains("key") || j["key"] != key) return false;
    Reference r;
    Image mask;
    if (!readImage(vdir + "/reference-a.exr", r.a).ok ||
        !readImage(vdir + "/reference-b.exr", r.b).ok ||
        !readImage(vdir + "/reference-mask.exr", mask).ok ||
        r.a.pixels.size() != r.b.pixels.size() || mask.width != r.a.width ||
        mask.height != r.a.height || mask.channels != 1)
        return false;
    for (float m : mask.pixels)
        r.mask.push_back(m > 0.5f);
    r.sppPerHalf = j.value("spp_per_half", 0);
    r.rounds = j.value("rounds", 0);
    r.seconds = j.value("seconds", 0.0);
    finishReference(&r);
    *ref = std::move(r);
    return true;
}

// The mean, noise and band of the reference's halves.
void finishReference(Reference* ref) {
    ref->mean = ref->a;
    for (size_t i = 0; i < ref->mean.pixels.size(); ++i)
        ref->mean.pixels[i] = 0.5f * (ref->a.pixels[i] + ref->b.pixels[i]);
    // relMSE(A, B) is about twice a half's noise; their mean has a quarter of it.
    ref->noise = relMse(ref->a, ref->b, ref->mask) / 4;
    ref->band = bandPass(ref->mean, ref->mask, 1, 4);
    ref->bandEnergy = relativeBandEnergy(ref->band, ref->mean, ref->mask);
}

} // namespace

int runStudy(const StudyOptions& o) {
    const auto tStudy = Clock::now();
    const ShippedHead head = shippedHead();
    if (head.path.empty()) {
        std::fprintf(stderr, "study: the shipped head is not installed\n");
        return 1;
    }
    const std::string dir = o.outputDir;
    const std::string truthDir = o.truthDir.empty() ? dir + "/truth" : o.truthDir;
    fs::create_directories(dir);

    // The smooth head, for aiming the views (and the simulate route's region).
    SceneDesc base;
    GltfLoadOptions lo;
    lo.refineLevel = 3;
    if (std::string e = loadGltf(head.path, lo, &base); !e.empty()) {
        std::fprintf(stderr, "study: %s\n", e.c_str());
        return 1;
    }
    World baseWorld;
    std::string err;
    baseWorld.build(base, WorldOptions(), &err);
    std::vector<View> views = studyViews(baseWorld, head.unitsPerMm, o.quick);

    // 1. The truth, with the simulate route over what the close-up sees.
    TruthJob truth;
    truth.mesh = head.path;
    truth.unitsPerMm = head.unitsPerMm;
    truth.size = o.quick ? 512 : 4096;
    truth.baseLevel = o.quick ? 2 : 3;
    truth.outputDir = truthDir;
    truth.profileWalks = o.quick ? 100000 : 1000000;
    truth.simulateSpp = o.quick ? 8 : 64;
    // From every view, whichever --views runs: the truth (and so each view's reference) is the
    // same for a part of the study as for the whole.
    for (const View& v : views) {
        if (v.name != "closeup") continue;
        const Camera cam(v.camera, v.width, v.height);
        Vec2 lo2(1), hi2(0);
        for (int y = 0; y < v.height; y += 2)
            for (int x = 0; x < v.width; x += 2) {
                SurfaceHit hit;
                if (!baseWorld.intersect(cam.generateRay(x + 0.5f, y + 0.5f, Vec2(0.5f)), &hit))
                    continue;
                lo2 = glm::min(lo2, hit.uv);
                hi2 = glm::max(hi2, hit.uv);
            }
        // The walk reaches a few mean free paths past the view: a margin of 8 mm in uv.
        const float margin = 0.0035f;
        if (hi2.x > lo2.x)
            truth.simulateRegion =
                Vec4(glm::max(lo2 - margin, Vec2(0)), glm::min(hi2 + margin, Vec2(1)));
    }
    std::printf("study: truth asset in %s (made once, then skipped while up to date); simulate "
                "route over uv (%.4f, %.4f)-(%.4f, %.4f)\n",
                truthDir.c_str(), truth.simulateRegion.x, truth.simulateRegion.y,
                truth.simulateRegion.z, truth.simulateRegion.w);
    if (!o.views.empty())
        views.erase(std::remove_if(views.begin(), views.end(),
                                   [&](const View& v) {
                                       return std::find(o.views.begin(), o.views.end(), v.name) ==
                                              o.views.end();
                                   }),
                    views.end());
    const auto tTruth = Clock::now();
    // Progress: a line per stage and tenth.
    auto last = std::make_shared<std::pair<std::string, int>>("", -1);
    const JobOutcome made = runTruthJob(truth, [last, tTruth](const std::string& stage, double f) {
        const int tenth = int(f * 10);
        if (stage == last->first && tenth == last->second) return;
        *last = {stage, tenth};
        std::printf("  truth: %s %d%% (%.0f s)\n", stage.c_str(), tenth * 10, since(tTruth));
        std::fflush(stdout);
    });
    if (!made.ok) {
        for (const std::string& e : made.errors)
            std::fprintf(stderr, "study: %s\n", e.c_str());
        return 1;
    }
    const double truthSeconds = since(tTruth);
    Scenes scenes;
    if (std::string e = loadScenes(truthDir, &scenes); !e.empty()) {
        std::fprintf(stderr, "study: %s\n", e.c_str());
        return 1;
    }

    const int fast = o.quick ? 16 : 512, walkMax = o.quick ? 16 : 256;
    const std::vector<Method> methods = {
        {"wavelength", "wavelength (convolution maps)", SceneKind::Maps, ShadingMode::Wavelength,
         fast, RGB(0.85f, 0.15f, 0.1f)},
        {"wavelength-sim", "wavelength (simulated maps)", SceneKind::MapsSimulated,
         ShadingMode::Wavelength, fast, RGB(0.95f, 0.55f, 0.1f)},
        {"normal-map", "normal-map", SceneKind::Maps, ShadingMode::NormalMap, fast,
         RGB(0.2f, 0.45f, 0.9f)},
        {"geometry", "geometry (no maps)", SceneKind::Maps, ShadingMode::Geometry, fast,
         RGB(0.45f, 0.45f, 0.45f)},
        {"hybrid", "hybrid (wavelength + far irradiance)", SceneKind::Maps, ShadingMode::Hybrid,
         fast, RGB(0.9f, 0.2f, 0.6f)},
        {"sss-dipole", "sss-dipole", SceneKind::Maps, ShadingMode::SssDipole, o.quick ? 4 : 64,
         RGB(0.55f, 0.2f, 0.75f)},
        {"sss-randomwalk", "sss-randomwalk (truth geometry)", SceneKind::Truth,
         ShadingMode::SssRandomWalk, walkMax, RGB(0.1f, 0.6f, 0.3f)},
    };

    // Built geometry kept between views (the views differ in their lights only): one cache per
    // scene, as a cache keeps the meshes of one scene.
    GeometryCache truthCache, mapsCache, simCache;
    std::vector<ViewResult> results;
    bool failed = false;
    std::vector<std::string> assertionFailures;
    for (const View& view : views) {
        const auto tView = Clock::now();
        ViewResult vr;
        vr.view = view;
        std::printf("\nstudy: view '%s' (%s), %dx%d\n", view.name.c_str(), view.title.c_str(),
                    view.width, view.height);
        auto t0 = Clock::now();
        std::unique_ptr<World> truthWorld = buildWorld(scenes.truth, view, &truthCache, 0, &err);
        vr.truthBuildSeconds = since(t0);
        t0 = Clock::now();
        std::unique_ptr<World> mapsWorld = buildWorld(scenes.maps, view, &mapsCache, 0, &err);
        std::unique_ptr<World> simWorld = scenes.haveSim && view.name == "closeup"
                                              ? buildWorld(scenes.mapsSim, view, &simCache, 0, &err)
                                              : nullptr;
        vr.mapsBuildSeconds = since(t0);
        if (!truthWorld || !mapsWorld) {
            std::fprintf(stderr, "study: %s\n", err.c_str());
            return 1;
        }
        vr.truthTriangles = truthWorld->stats().outputTriangles;
        std::printf("  truth: %zu triangles (built in %.1f s); maps: %zu triangles\n",
                    vr.truthTriangles, vr.truthBuildSeconds, mapsWorld->stats().outputTriangles);

        // 2. The contestants.
        for (const Method& m : methods) {
            if (!o.methods.empty() &&
                std::find(o.methods.begin(), o.methods.end(), m.id) == o.methods.end())
                continue;
            const World* w = m.scene == SceneKind::Truth  ? truthWorld.get()
                             : m.scene == SceneKind::Maps ? mapsWorld.get()
                                                          : simWorld.get();
            if (!w) continue;
            vr.curves.push_back(
                runMethod(m, *w, view, o.threads, o.quick ? 1.5f : view.dipoleSpacingMm));
            const Curve& c = vr.curves.back();
            std::printf("  %-32s %4d spp in %7.2f s\n", m.label.c_str(), c.steps.back().spp,
                        c.steps.back().seconds);
            for (size_t b = 0, e; b < c.setupReport.size(); b = e + 1) { // set-up, indented
                e = c.setupReport.find('\n', b);
                if (e == std::string::npos) e = c.setupReport.size();
                std::printf("    set-up: %s\n", c.setupReport.substr(b, e - b).c_str());
            }
        }
        // 3. The reference, grown until its noise is a tenth of the best contestant's error.
        int spp = o.referenceSpp > 0 ? o.referenceSpp : (o.quick ? 64 : 256);
        const double cap = o.referenceCap > 0 ? o.referenceCap : (o.quick ? 60.0 : 420.0);
        const std::string vdir = dir + "/" + view.name;
        const json key = referenceKey(view, truthDir, spp, cap, o.quick);
        bool cached = o.reuseReference && loadReference(vdir, key, &vr.ref);
        if (cached)
            std::printf("  reference: reused from %s (%d spp per half, %.1f s when made)\n",
                        vdir.c_str(), vr.ref.sppPerHalf, vr.ref.seconds);
        for (;;) {
            if (!cached) renderReference(*truthWorld, view, spp, o.threads, &vr.ref);
            cached = false;
            const Image refDisplay = toDisplayImage(vr.ref.mean);
            double best = INFINITY;
            for (Curve& c : vr.curves) {
                for (Step& s : c.steps)
                    score(s, vr.ref, refDisplay);
                if (c.method->mode != ShadingMode::SssRandomWalk)
                    best = std::min(best, c.steps.back().relMse);
            }
            vr.referenceGood = vr.ref.noise <= 0.1 * best;
            std::printf("  reference: %d spp per half in %.1f s, noise relMSE %.2e, best "
                        "contestant %.2e (%s)\n",
                        vr.ref.sppPerHalf, vr.ref.seconds, vr.ref.noise, best,
                        vr.referenceGood ? "a tenth or less: good" : "more than a tenth");
            if (vr.referenceGood || o.referenceSpp > 0 || vr.ref.seconds * 2 > cap) break;
            spp = vr.ref.sppPerHalf; // doubles the total
        }
        saveReference(vdir, key, vr.ref);
        if (!vr.referenceGood) {
            vr.note = "the reference's own noise is more than a tenth of the best contestant's "
                      "error: its figures cannot judge the methods (raise the reference's "
                      "samples or time cap)";
            failed = true;
        }
        // Physical checks (the --quick assertions hold in every run).
        const RGB be = vr.ref.bandEnergy;
        if (view.name == "closeup" && !(be.x < be.z))
            assertionFailures.push_back(view.name + ": the reference's red channel carries no "
                                                    "less band-pass detail than its blue");
        for (const Curve& c : vr.curves) {
            for (const Step& s : c.steps)
                if (!allFinite(s.image))
                    assertionFailures.push_back(view.name + ": " + c.method->id +
                                                " has a non-finite pixel");
            if (c.counters.nonFiniteSamples || c.counters.negativeSamples)
                assertionFailures.push_back(view.name + ": " + c.method->id +
                                            " had NaN/Inf or negative samples");
        }
        if (!allFinite(vr.ref.mean) || vr.ref.counters.nonFiniteSamples ||
            vr.ref.counters.negativeSamples)
            assertionFailures.push_back(view.name + ": the reference has non-finite samples");
        std::printf("  view '%s': %.0f s\n", view.name.c_str(), since(tView));
        results.push_back(std::move(vr));
    }
    const double studySeconds = since(tStudy);

    // 4. Figures and summary.
    json summary;
    summary["attribution"] = kHeadAttribution;
    summary["truth"] = {{"dir", truthDir},
                        {"size", truth.size},
                        {"seconds_this_run", truthSeconds},
                        {"simulate_region",
                         {truth.simulateRegion.x, truth.simulateRegion.y, truth.simulateRegion.z,
                          truth.simulateRegion.w}}};
    summary["quick"] = o.quick;
    summary["seconds"] = studySeconds;
    std::ostringstream md;
    md << "# Dermis study: skin methods against the random walk on true geometry\n\n"
       << "Command: `dermis-bench study -o " << dir << (o.quick ? " --quick" : "")
       << "`. Head: " << kHeadAttribution << ".\n\n"
       << "Reference: sss-randomwalk on the displaced head (the relief of `dermis-preprocess "
          "truth` as geometry). Contestants render the same smooth surface (the head's Loop "
          "limit surface) with the maps made from that relief and medium. relMSE = mean (I - "
          "R)^2 / (R^2 + 0.01) over the head's pixels (without the silhouette); band = relative "
          "error of the band between Gaussian blurs of 1 and 4 pixels, per colour channel.\n\n"
       << "Study time " << fmt("%.0f", studySeconds) << " s on this machine (truth asset "
       << fmt("%.0f", truthSeconds) << " s of it).\n";
    for (const ViewResult& vr : results) {
        const View& v = vr.view;
        const std::string vdir = dir + "/" + v.name;
        fs::create_directories(vdir);
        writeImageAtomic(vdir + "/reference.exr", vr.ref.mean);
        const Curve* wave = nullptr;
        const Curve* walk = nullptr;
        for (const Curve& c : vr.curves) {
            if (c.method->id == "wavelength") wave = &c;
            if (c.method->id == "sss-randomwalk") walk = &c;
        }
        const double budget = wave ? wave->steps.back().seconds : 1;
        // Equal-time images and error maps.
        std::vector<Image> row, maps;
        std::vector<std::string> labels, mapLabels;
        row.push_back(toDisplayImage(vr.ref.mean));
        labels.push_back("reference");
        maps.push_back(Image(v.width, v.height, 3, 1.0f));
        mapLabels.push_back("relative error, 0 to 0.5");
        for (const Curve& c : vr.curves) {
            const Step& s = stepAtTime(c, budget);
            row.push_back(toDisplayImage(s.image));
            labels.push_back(c.method->id + " " + std::to_string(s.spp) + " spp");
            writeImageAtomic(vdir + "/" + c.method->id + ".png", row.back(), 8);
            maps.push_back(errorHeatMap(s.image, vr.ref.mean, vr.ref.mask, 0.5f));
            mapLabels.push_back(c.method->id);
            writeImageAtomic(vdir + "/" + c.method->id + "-error.png", maps.back(), 8);
            // The last step, linear: for comparisons of one's own.
            writeImageAtomic(vdir + "/" + c.method->id + "-last.exr", c.steps.back().image);
        }
        row.insert(row.end(), maps.begin(), maps.end());
        labels.insert(labels.end(), mapLabels.begin(), mapLabels.end());
        const Image sheet = composeSheet(row, labels,
                                         {"Dermis study, view '" + v.name + "': " + v.title +
                                              "; images at equal time (" + fmt("%.2f", budget) +
                                              " s, the wavelength method's), relative error below",
                                          std::string("Head: ") + kHeadAttribution},
                                         int(vr.curves.size()) + 1);
        writeImageAtomic(dir + "/" + v.name + "-sheet.png", sheet, 8);
        // Error against time.
        LogLogPlot plot;
        plot.title = "relMSE against time: " + v.name;
        plot.xLabel = "seconds (2 cores)";
        plot.yLabel = "relMSE";
        plot.footnote = std::string("Head: ") + kHeadAttribution;
        for (const Curve& c : vr.curves) {
            PlotSeries s;
            s.name = c.method->id;
            s.color = c.method->color;
            for (const Step& st : c.steps) {
                s.x.push_back(st.seconds);
                s.y.push_back(st.relMse);
            }
            plot.series.push_back(s);
        }
        PlotSeries noise;
        noise.name = "reference noise";
        noise.color = RGB(0);
        if (!vr.curves.empty()) {
            noise.x = {vr.curves.front().steps.front().seconds * 0.5, budget * 4};
            noise.y = {vr.ref.noise, vr.ref.noise};
        }
        plot.series.push_back(noise);
        writePlotSvg(plot, dir + "/error-vs-time-" + v.name + ".svg");
        writeImageAtomic(dir + "/error-vs-time-" + v.name + ".png", renderPlot(plot), 8);

        // Tables.
        // The walk's error at 256 spp (its last step in a quick study).
        double walk256 = -1;
        if (walk)
            for (const Step& s : walk->steps)
                if (s.spp <= 256) walk256 = s.relMse;
        const double walk256Time = walk ? walk->steps.back().seconds : -1;
        json jv;
        jv["title"] = v.title;
        jv["width"] = v.width;
        jv["height"] = v.height;
        jv["pixel_mm"] = v.pixelMm;
        jv["reference"] = {
            {"spp_per_half", vr.ref.sppPerHalf},
            {"seconds", vr.ref.seconds},
            {"noise_relmse", vr.ref.noise},
            {"good", vr.referenceGood},
            {"band_energy_rgb", {vr.ref.bandEnergy.x, vr.ref.bandEnergy.y, vr.ref.bandEnergy.z}},
            {"truth_triangles", vr.truthTriangles},
            {"truth_build_seconds", vr.truthBuildSeconds}};
        md << "\n## " << v.name << ": " << v.title << "\n\n"
           << "![" << v.name << "](" << v.name << "-sheet.png)\n\n"
           << "![error against time](error-vs-time-" << v.name << ".png)\n\n"
           << "Reference: " << vr.ref.sppPerHalf << " spp per half, " << fmt("%.1f", vr.ref.seconds)
           << " s, its noise relMSE " << fmt("%.2e", vr.ref.noise)
           << (vr.referenceGood ? "" : " (**too noisy: more than a tenth of the best error**)")
           << "; band energy R/G/B " << fmt("%.2e", vr.ref.bandEnergy.x) << " / "
           << fmt("%.2e", vr.ref.bandEnergy.y) << " / " << fmt("%.2e", vr.ref.bandEnergy.z) << "; "
           << vr.truthTriangles << " triangles.\n\n";
        if (!vr.note.empty()) md << "**" << vr.note << "**\n\n";
        md << "| method | spp | s | relMSE floor | debiased | display | band R | band G | band B "
              "| to walk-256 error | at equal time | speed-up over walk (at 1.25 x floor) | "
              "Pareto |\n"
           << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
        for (const Curve& c : vr.curves) {
            const Step& last = c.steps.back();
            const bool pareto = onParetoFront(c, vr.curves);
            const Step& eq = stepAtTime(c, budget);
            const double tWalkErr = walk256 > 0 ? timeToReach(c, walk256) : -1;
            // Speed-up to equal error: at 1.25 times this method's floor (where its curve
            // has flattened), the walk's time to that error over this method's.
            double speedup = -1;
            if (walk && c.method->mode != ShadingMode::SssRandomWalk) {
                const double target = 1.25 * last.relMse;
                const double tw = timeToReachUnbiased(*walk, target);
                const double tm = timeToReach(c, target);
                if (tw > 0 && tm > 0) speedup = tw / tm;
            }
            md << "| " << c.method->label << " | " << last.spp << " | " << fmt("%.2f", last.seconds)
               << " | " << fmt("%.3e", last.relMse) << " | " << fmt("%.3e", last.relMseDebiased)
               << " | " << fmt("%.3e", last.displayRelMse) << " | " << fmt("%.3f", last.band.x)
               << " | " << fmt("%.3f", last.band.y) << " | " << fmt("%.3f", last.band.z) << " | "
               << timeCell(tWalkErr) << " | " << fmt("%.3e", eq.relMse) << " | "
               << (speedup > 0 ? fmt("%.0fx", speedup) : std::string("-")) << " | "
               << (pareto ? "yes" : "no") << " |\n";
            json jm;
            jm["label"] = c.method->label;
            jm["time_to_walk_256spp_error_s"] = tWalkErr;
            jm["walk_256spp_error"] = walk256;
            jm["walk_256spp_seconds"] = walk256Time;
            jm["error_at_equal_time"] = eq.relMse;
            jm["speedup_over_walk_to_equal_error"] = speedup;
            jm["pareto"] = pareto;
            jm["setup_seconds"] = c.setupSeconds;
            jm["nonfinite_samples"] = c.counters.nonFiniteSamples;
            jm["negative_samples"] = c.counters.negativeSamples;
            for (const Step& s : c.steps)
                jm["steps"].push_back({{"spp", s.spp},
                                       {"seconds", s.seconds},
                                       {"relmse", s.relMse},
                                       {"relmse_debiased", s.relMseDebiased},
                                       {"display_relmse", s.displayRelMse},
                                       {"band_rgb", {s.band.x, s.band.y, s.band.z}}});
            jv["methods"][c.method->id] = jm;
        }
        summary["views"][v.name] = jv;
    }
    if (!assertionFailures.empty()) {
        md << "\n## Failed checks\n\n";
        for (const std::string& a : assertionFailures) {
            md << "- " << a << "\n";
            std::fprintf(stderr, "study: check failed: %s\n", a.c_str());
        }
    }
    summary["failed_checks"] = assertionFailures;
    std::ofstream(dir + "/summary.json") << summary.dump(1) << "\n";
    std::ofstream(dir + "/summary.md") << md.str();
    std::printf("\nstudy: %.0f s; wrote %s/summary.md, summary.json, the sheets and plots\n",
                studySeconds, dir.c_str());
    if (!assertionFailures.empty()) return 1;
    if (failed) {
        std::fprintf(stderr, "study: the reference was too noisy in some view (see the summary)\n");
        return 1;
    }
    return 0;
}

} // namespace dermis::bench
