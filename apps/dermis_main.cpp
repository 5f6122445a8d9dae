// dermis: the standalone renderer.
//   dermis render SCENE.gltf|.glb -o OUT.png|.exr [options]
//   dermis demo [-o DIR]      the shipped head with the project's maps, in the fast modes
#include "cli_common.h"
#include "demo_scene.h"
#include "head_asset.h"
#include "head_demo.h"

#include "core/cli.h"
#include "core/log.h"
#include "render/framing.h"
#include "render/gltf_loader.h"
#include "render/output.h"
#include "render/renderer.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <vector>

using namespace dermis;
namespace fs = std::filesystem;

namespace {

int fail(const std::string& msg) {
    std::fprintf(stderr, "dermis: %s\n", msg.c_str());
    return 2;
}

struct Args {
    std::string scene, out;
    RenderSettings settings;
    std::string camera;
    std::vector<Aov> aovs{Aov::Color};
    int refine = -1;
    std::string edgeLength; // "0.1mm" or "0.002" (scene units)
    std::string dome;
    std::vector<int> debugSample; // x, y, sample
    bool quiet = false;
    // demo
    int mapSize = 2048;
    std::string demoScene = "head";
};

// Options that `render` and `demo` share.
void addRenderOptions(CLI::App& app, Args& a) {
    RenderSettings& s = a.settings;
    app.add_option("--spp", s.samplesPerPixel, "samples per pixel")->check(CLI::Range(1, 1 << 24));
    app.add_option("--width", s.width, "image width")->check(CLI::Range(1, 65536));
    app.add_option("--height", s.height, "image height")->check(CLI::Range(1, 65536));
    app.add_option("--seed", s.seed, "random seed; same seed, same image, any thread count");
    app.add_option("--threads", s.threads, "worker threads (0: all cores)")
        ->check(CLI::Range(0, 4096));
    app.add_flag("-q,--quiet", a.quiet, "no progress bar or summary");
}

void addRenderCommand(CLI::App& app, Args& a) {
    CLI::App* r = app.add_subcommand("render", "Renders a glTF scene to an image.");
    r->add_option("scene", a.scene, "SCENE.gltf or SCENE.glb")->required();
    r->add_option("-o,--output", a.out, "OUT.png, .jpg or .exr (the first AOV)")->required();
    addRenderOptions(*r, a);
    r->add_option("--camera", a.camera,
                  "camera of the scene by name or index (default: the "
                  "first; none: framed automatically)");
    r->add_option_function<std::vector<std::string>>(
         "--aov",
         [&a](const std::vector<std::string>& names) {
             a.aovs.clear();
             for (const std::string& n : names) {
                 Aov aov;
                 parseAov(n, &aov);
                 a.aovs.push_back(aov);
             }
         },
         "comma-separated, the first to OUT, others to OUT's name + .AOV: " + aovNameList())
        ->delimiter(',')
        ->check(CLI::Validator(
            [](std::string& v) {
                Aov aov;
                return parseAov(v, &aov) ? std::string() : "unknown AOV '" + v + "'";
            },
            "AOV"));
    cli::addEnumOption<ShadingMode>(
        *r, "--mode", parseShadingMode, [&a](ShadingMode m) { a.settings.shading.mode = m; },
        "every material in this mode (default: each material's own)", shadingModeNameList());
    cli::addEnumOption<NormalMapChoice>(
        *r, "--normal-map", parseNormalMapChoice,
        [&a](NormalMapChoice c) { a.settings.shading.normalMapChoice = c; },
        "the map normal-map mode uses", normalMapChoiceNameList());
    DipoleSettings& d = a.settings.dipole;
    r->add_option("--dipole-spacing", d.sampleSpacingMm,
                  "sss-dipole: distance between irradiance samples (mm)")
        ->check(CLI::Range(0.01f, 100.0f));
    r->add_option("--dipole-rays", d.irradianceRays,
                  "sss-dipole: light samples per irradiance sample")
        ->check(CLI::Range(1, 4096));
    r->add_option("--dipole-bounce-rays", d.bounceRays,
                  "sss-dipole: cosine samples per irradiance sample (paths with interreflection)")
        ->check(CLI::Range(0, 4096));
    r->add_option("--dipole-error", d.maxSolidAngle,
                  "sss-dipole: octree solid-angle criterion (sr)")
        ->check(CLI::Range(1e-6f, 4 * kPi));
    r->add_flag("--dipole-direct-only{false}", d.indirect,
                "sss-dipole: irradiance from direct light only (default: interreflection too)");
    HybridSettings& h = a.settings.hybrid;
    r->add_option("--hybrid-radius", h.nearRadiusMm,
                  "hybrid: light leaving within this distance of its entry is the wavelength "
                  "shading's (mm)")
        ->check(CLI::Range(0.0f, 100.0f));
    r->add_option("--hybrid-spacing", h.cache.sampleSpacingMm,
                  "hybrid: distance between irradiance samples (mm)")
        ->check(CLI::Range(0.01f, 100.0f));
    r->add_option("--max-depth", a.settings.maxDepth, "maximum path depth")
        ->check(CLI::Range(0, 1024));
    r->add_option("--refine", a.refine, "subdivide every mesh N levels (Loop for triangles)")
        ->check(CLI::Range(0, 8));
    r->add_option("--edge-length", a.edgeLength,
                  "refine (and displace) to edges of about this length: scene units, or mm "
                  "with the suffix mm (0.1mm)")
        ->check(CLI::Validator(
            [](std::string& v) {
                const bool mm = v.size() > 2 && v.compare(v.size() - 2, 2, "mm") == 0;
                try {
                    const double x = std::stod(mm ? v.substr(0, v.size() - 2) : v);
                    return x > 0 && std::isfinite(x) ? std::string()
                                                     : std::string("must be positive");
                } catch (...) {
                    return std::string("must be a length, e.g. 0.1mm or 0.002");
                }
            },
            "LENGTH"));
    r->add_option("--dome", a.dome, "add a lat-long dome light from FILE");
    r->add_option("--debug-sample", a.debugSample,
                  "replay one sample (pixel X,Y, sample S) and print each bounce")
        ->delimiter(',')
        ->expected(3)
        ->type_name("X,Y,S")
        ->check(CLI::NonNegativeNumber);
}

std::string aovPath(const std::string& out, Aov aov, bool first) {
    if (first) return out;
    const fs::path p(out);
    return (p.parent_path() / (p.stem().string() + "." + aovName(aov) + p.extension().string()))
        .string();
}

// Renders a scene description and writes the AOVs. Returns the exit code.
int renderScene(SceneDesc& scene, const Args& a, const std::string& label) {
    RenderSettings settings = a.settings;
    const std::string fixes = validateSettings(settings);
    if (!fixes.empty()) return fail(fixes);
    if (!a.dome.empty()) {
        LightDesc dome;
        dome.name = "dome " + a.dome;
        dome.type = LightType::Dome;
        dome.texture.path = a.dome;
        scene.lights.push_back(dome);
    }
    ensureLight(scene);
    World world;
    std::string error;
    WorldOptions wo;
    if (!a.edgeLength.empty()) {
        wo.edgeLengthInMm =
            a.edgeLength.size() > 2 && a.edgeLength.compare(a.edgeLength.size() - 2, 2, "mm") == 0;
        wo.targetEdgeLength = std::stof(
            wo.edgeLengthInMm ? a.edgeLength.substr(0, a.edgeLength.size() - 2) : a.edgeLength);
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (!world.build(scene, wo, &error)) return fail(error);
    const double buildSeconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!a.quiet)
        for (const MeshRefinement& m : world.stats().refinements)
            std::printf("mesh '%s': %s level %d%s, %zu triangles, %.0f MB, %.2f s\n",
                        m.name.c_str(), m.displaced ? "displaced," : "refined", m.level,
                        m.edgeLength > 0
                            ? (" (edges about " + std::to_string(m.edgeLength) + " units)").c_str()
                            : "",
                        m.triangles, m.bytes / 1e6, m.seconds);
    CameraDesc cam;
    if (!a.camera.empty()) {
        long long idx = -1;
        for (size_t i = 0; i < scene.cameraNames.size(); ++i)
            if (scene.cameraNames[i] == a.camera) idx = (long long)i;
        if (idx < 0 && !parseInt(a.camera, 0, (long long)scene.cameras.size() - 1, &idx))
            return fail("camera '" + a.camera + "' not found in " + label + " (" +
                        std::to_string(scene.cameras.size()) + " camera(s))");
        cam = scene.cameras[size_t(idx)];
    } else if (!scene.cameras.empty()) {
        cam = scene.cameras[0];
    } else {
        cam = frameBounds(world.boundsMin(), world.boundsMax(), 30,
                          float(settings.width) / settings.height);
    }
    Renderer renderer(world, Camera(cam, settings.width, settings.height), settings);
    if (a.debugSample.size() == 3) {
        const int x = a.debugSample[0], y = a.debugSample[1], s = a.debugSample[2];
        if (x >= settings.width || y >= settings.height)
            return fail("--debug-sample: pixel (" + std::to_string(x) + ", " + std::to_string(y) +
                        ") is outside the " + std::to_string(settings.width) + "x" +
                        std::to_string(settings.height) + " image");
        std::string log;
        const RGB L = renderer.debugSample(x, y, s, &log);
        std::printf("sample %d of pixel (%d, %d), seed %llu:\n%sradiance (%.6g, %.6g, %.6g)\n", s,
                    x, y, (unsigned long long)settings.seed, log.c_str(), L.x, L.y, L.z);
        return 0;
    }
    ProgressBar bar("rendering");
    const auto t1 = std::chrono::steady_clock::now();
    renderer.renderAll([&](int done, int total) {
        if (!a.quiet) bar.update(double(done) / total);
    });
    bar.finish();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    for (size_t i = 0; i < a.aovs.size(); ++i) {
        const std::string path = aovPath(a.out, a.aovs[i], i == 0);
        const std::string err = writeAov(renderer.film(), a.aovs[i], path);
        if (!err.empty()) return fail(err);
        if (!a.quiet) std::printf("wrote %s (%s)\n", path.c_str(), aovName(a.aovs[i]));
    }
    if (!a.quiet) {
        std::fputs(renderer.setupReport().c_str(), stdout);
        const PathCounters& c = renderer.counters();
        const double samples = double(settings.width) * settings.height * settings.samplesPerPixel;
        std::printf("%s: %dx%d, %d spp, mode %s: build %.2fs (%zu triangles), set-up %.2fs, "
                    "render %.2fs, "
                    "%.2f Msamples/s, %.2f Mrays/s, %llu NaN/Inf samples dropped, %llu "
                    "negative clamped\n",
                    label.c_str(), settings.width, settings.height, settings.samplesPerPixel,
                    settings.shading.mode ? shadingModeName(*settings.shading.mode) : "material",
                    buildSeconds, world.stats().outputTriangles, renderer.setupSeconds(), seconds,
                    samples / seconds * 1e-6, double(c.rays()) / seconds * 1e-6,
                    (unsigned long long)c.nonFiniteSamples, (unsigned long long)c.negativeSamples);
    }
    return 0;
}

int cmdRender(Args& a) {
    SceneDesc scene;
    GltfLoadOptions lo;
    lo.refineLevel = std::max(a.refine, 0);
    const std::string loadErr = loadGltf(a.scene, lo, &scene);
    if (!loadErr.empty()) return fail(loadErr);
    return renderScene(scene, a, fs::path(a.scene).filename().string());
}

// The procedural skin patch (the plugin tests' asset): written, then rendered in the fast modes.
int patchDemo(Args& a, const std::string& dir) {
    DemoScene demo;
    const std::string genErr = generateDemoScene(dir, &demo);
    if (!genErr.empty()) return fail(genErr);
    std::printf("demo scene: %s (procedural skin patch with pores and wrinkles, procedural sky)\n",
                demo.gltfPath.c_str());
    for (ShadingMode mode :
         {ShadingMode::Wavelength, ShadingMode::NormalMap, ShadingMode::Geometry}) {
        SceneDesc scene;
        const std::string loadErr = loadGltf(demo.gltfPath, GltfLoadOptions(), &scene);
        if (!loadErr.empty()) return fail(loadErr);
        Args m = a;
        m.settings.shading.mode = mode;
        if (m.dome.empty()) m.dome = demo.skyPath;
        m.out = (fs::path(dir) / (std::string("skin-") + shadingModeName(mode) + ".png")).string();
        const int rc = renderScene(scene, m, std::string("demo ") + shadingModeName(mode));
        if (rc) return rc;
    }
    return 0;
}

int cmdDemo(Args& a) {
    const std::string dir = a.out.empty() ? "dermis-demo" : a.out;
    if (a.demoScene == "patch") return patchDemo(a, dir);
    HeadDemoOptions o;
    o.dir = dir;
    o.settings = a.settings;
    o.mapSize = a.mapSize;
    o.quiet = a.quiet;
    std::vector<std::string> written;
    if (const std::string err = runHeadDemo(o, &written); !err.empty()) return fail(err);
    for (const std::string& w : written)
        std::printf("wrote %s\n", w.c_str());
    std::printf("open %s/head-sheet.png to compare (head: %s)\n", dir.c_str(), kHeadAttribution);
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    setLogSink([](LogLevel l, const std::string& m) {
        if (l >= LogLevel::Warning) std::fprintf(stderr, "dermis: %s\n", m.c_str());
    });
    CLI::App app("dermis: renders skin with wavelength-dependent normal maps (and the "
                 "references they are measured against).",
                 "dermis");
    cli::configure(app, "dermis");
    app.require_subcommand(1);
    Args a;
    a.settings.samplesPerPixel = 64;
    a.settings.width = a.settings.height = 640;
    addRenderCommand(app, a);
    CLI::App* demo = app.add_subcommand(
        "demo", "The shipped head (Lee Perry-Smith, CC BY 3.0) with maps the project makes, in "
                "the fast modes, and a side-by-side sheet; --scene patch: the procedural skin "
                "patch (and its USD asset).");
    demo->add_option("-o,--output", a.out, "output folder (default dermis-demo)");
    addRenderOptions(*demo, a);
    demo->add_option("--map-size", a.mapSize, "width and height of the head's maps")
        ->check(CLI::Range(256, 8192));
    demo->add_option("--scene", a.demoScene, "head or patch")
        ->check(CLI::IsMember({"head", "patch"}));
    if (const int status = cli::parse(app, argc, argv); status >= 0) return status;
    if (app.got_subcommand("render")) return cmdRender(a);
    return cmdDemo(a);
}
