// dermis: the standalone renderer.
//   dermis render SCENE.gltf|.glb -o OUT.png|.exr [options]
//   dermis demo [-o DIR]      the shipped head with the project's maps, in the fast modes
#include "cli_common.h"
#include "demo_scene.h"
#include "farm.h"
#include "head_asset.h"
#include "head_demo.h"

#include "core/cli.h"
#include "core/log.h"
#include "render/framing.h"
#include "render/gltf_loader.h"
#include "render/output.h"
#include "render/renderer.h"
#include "render/tile_file.h"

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
    std::vector<std::string> scenes;
    std::string out;
    RenderSettings settings;
    std::vector<std::string> cameras;
    int firstFrame = 1;
    std::string tile;                             // "I/N"
    std::vector<int> crop;                        // x0, y0, x1, y1
    std::vector<std::string> tiles, mergeOutputs; // merge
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
    r->add_option("scene", a.scenes, "SCENE.gltf or SCENE.glb; several: one frame each")
        ->required();
    r->add_option("-o,--output", a.out,
                  "OUT.png, .jpg or .exr (the first AOV); #### is the frame number")
        ->required();
    addRenderOptions(*r, a);
    r->add_option("--camera", a.cameras,
                  "cameras of each scene by name or index, comma-separated, one frame each "
                  "(default: the first; none: framed automatically; all: every camera)")
        ->delimiter(',');
    r->add_option("--first-frame", a.firstFrame, "number of the first frame (in -o's ####)");
    addTileOptions(*r, a.tile, a.crop, "");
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

// The scene's lights plus the --dome, and its World (refinements printed). Returns "" or an error.
std::string buildWorld(SceneDesc& scene, const Args& a, World& world, double* seconds) {
    if (!a.dome.empty()) {
        LightDesc dome;
        dome.name = "dome " + a.dome;
        dome.type = LightType::Dome;
        dome.texture.path = a.dome;
        scene.lights.push_back(dome);
    }
    ensureLight(scene);
    std::string error;
    WorldOptions wo;
    if (!a.edgeLength.empty()) {
        wo.edgeLengthInMm =
            a.edgeLength.size() > 2 && a.edgeLength.compare(a.edgeLength.size() - 2, 2, "mm") == 0;
        wo.targetEdgeLength = std::stof(
            wo.edgeLengthInMm ? a.edgeLength.substr(0, a.edgeLength.size() - 2) : a.edgeLength);
    }
    const auto t0 = std::chrono::steady_clock::now();
    if (!world.build(scene, wo, &error)) return error;
    *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!a.quiet)
        for (const MeshRefinement& m : world.stats().refinements)
            std::printf("mesh '%s': %s level %d%s, %zu triangles, %.0f MB, %.2f s\n",
                        m.name.c_str(), m.displaced ? "displaced," : "refined", m.level,
                        m.edgeLength > 0
                            ? (" (edges about " + std::to_string(m.edgeLength) + " units)").c_str()
                            : "",
                        m.triangles, m.bytes / 1e6, m.seconds);
    if (!a.quiet)
        for (const WorldStats::MaterialMemory& m : world.stats().materialMemory)
            std::printf("material '%s': normal set %.1f MB in memory\n", m.material.c_str(),
                        m.normalSetBytes / 1e6);
    return {};
}

// What makes a tile part of one frame, beyond the renderer's settings.
std::string frameText(const Args& a, const std::string& scenePath, long long camera) {
    return describeSettings(a.settings) + "scene=" + fs::path(scenePath).filename().string() +
           "\ncamera=" + std::to_string(camera) + "\nrefine=" + std::to_string(a.refine) +
           "\nedgeLength=" + a.edgeLength + "\ndome=" + fs::path(a.dome).filename().string() + "\n";
}

// Renders one frame of a built World and writes its AOVs (a tile file for --tile or --crop).
// Returns the exit code.
int renderFrame(const World& world, const SceneDesc& scene, const Args& a,
                const std::string& scenePath, long long cameraIndex, const std::string& out,
                const std::string& label, double buildSeconds) {
    RenderSettings settings = a.settings;
    const bool tiled = !a.tile.empty() || !a.crop.empty();
    TileHeader tile;
    if (const std::string err = frameWindow(a.tile, a.crop, settings.width, settings.height,
                                            &settings.crop, &tile.tileIndex, &tile.tileCount);
        !err.empty())
        return fail(err);
    const std::string fixes = validateSettings(settings);
    if (!fixes.empty()) return fail(fixes);
    const CameraDesc cam = cameraIndex >= 0 ? scene.cameras[size_t(cameraIndex)]
                                            : frameBounds(world.boundsMin(), world.boundsMax(), 30,
                                                          float(settings.width) / settings.height);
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
    if (tiled) {
        tile.imageWidth = settings.width;
        tile.imageHeight = settings.height;
        tile.window = settings.crop;
        tile.samplesPerPixel = settings.samplesPerPixel;
        tile.seed = settings.seed;
        tile.aovs = a.aovs;
        tile.jobText = frameText(a, scenePath, cameraIndex);
        std::vector<std::string> files{scenePath};
        if (!a.dome.empty()) files.push_back(a.dome);
        std::string err;
        tile.jobKey = jobKey(files, tile.jobText, &err);
        if (tile.jobKey.empty()) return fail(err);
        if (err = writeTile(renderer.film(), tile, out); !err.empty()) return fail(err);
        if (!a.quiet) std::printf("wrote tile %s (%s)\n", out.c_str(), a.tile.c_str());
    } else {
        for (size_t i = 0; i < a.aovs.size(); ++i) {
            const std::string path = aovPath(out, aovName(a.aovs[i]), i == 0);
            const std::string err = writeAov(renderer.film(), a.aovs[i], path);
            if (!err.empty()) return fail(err);
            if (!a.quiet) std::printf("wrote %s (%s)\n", path.c_str(), aovName(a.aovs[i]));
        }
    }
    if (!a.quiet) {
        std::fputs(renderer.setupReport().c_str(), stdout);
        const PathCounters& c = renderer.counters();
        const double samples = double(renderer.film().pixelCount()) * settings.samplesPerPixel;
        std::printf("%s: %dx%d, %d spp, mode %s: build %.2fs (%zu triangles), set-up %.2fs, "
                    "render %.2fs, "
                    "%.2f Msamples/s, %.2f Mrays/s, %llu NaN/Inf samples dropped, %llu "
                    "negative clamped\n",
                    label.c_str(), renderer.film().width(), renderer.film().height(),
                    settings.samplesPerPixel,
                    settings.shading.mode ? shadingModeName(*settings.shading.mode) : "material",
                    buildSeconds, world.stats().outputTriangles, renderer.setupSeconds(), seconds,
                    samples / seconds * 1e-6, double(c.rays()) / seconds * 1e-6,
                    (unsigned long long)c.nonFiniteSamples, (unsigned long long)c.negativeSamples);
    }
    return 0;
}

// Renders a loaded scene: each camera that --camera names is a frame, numbered from *frame.
int renderScene(SceneDesc& scene, const Args& a, const std::string& scenePath,
                const std::string& label, int* frame) {
    std::vector<long long> cameras;
    if (const std::string err = cameraIndices(a.cameras, scene, label, &cameras); !err.empty())
        return fail(err);
    World world;
    double buildSeconds = 0;
    if (const std::string err = buildWorld(scene, a, world, &buildSeconds); !err.empty())
        return fail(err);
    for (long long c : cameras) {
        const std::string out = framePath(a.out, (*frame)++);
        if (const int rc = renderFrame(world, scene, a, scenePath, c, out, label, buildSeconds))
            return rc;
    }
    return 0;
}

int cmdRender(Args& a) {
    const bool tiled = !a.tile.empty() || !a.crop.empty();
    if (tiled && fs::path(a.out).extension() != ".exr")
        return fail("--tile and --crop write a tile file: -o must end in .exr (got '" + a.out +
                    "'); `dermis merge` makes the images");
    const bool frames = a.scenes.size() > 1 || a.cameras.size() > 1 ||
                        (a.cameras.size() == 1 && a.cameras[0] == "all");
    if (frames && a.out.find('#') == std::string::npos)
        return fail("several frames (scenes x cameras) need a frame number in -o, as #### (got '" +
                    a.out + "')");
    int frame = a.firstFrame;
    for (const std::string& path : a.scenes) {
        SceneDesc scene;
        GltfLoadOptions lo;
        lo.refineLevel = std::max(a.refine, 0);
        const std::string loadErr = loadGltf(path, lo, &scene);
        if (!loadErr.empty()) return fail(loadErr);
        if (const int rc = renderScene(scene, a, path, fs::path(path).filename().string(), &frame))
            return rc;
    }
    return 0;
}

// Assembles tiles into the images one process would have written, refusing to overwrite.
int cmdMerge(const Args& a) {
    TileHeader frame;
    std::vector<Image> images;
    if (const std::string err = mergeTiles(a.tiles, &frame, &images); !err.empty())
        return fail(err);
    // Every output (each -o) of every AOV is checked before any is written.
    std::vector<std::string> paths;
    for (const std::string& out : a.mergeOutputs)
        for (size_t i = 0; i < frame.aovs.size(); ++i) {
            paths.push_back(aovPath(out, aovName(frame.aovs[i]), i == 0));
            if (fs::exists(paths.back()))
                return fail("'" + paths.back() + "' exists: a merge never overwrites a " +
                            "finished output (remove it to merge again)");
        }
    for (size_t k = 0; k < paths.size(); ++k) {
        const size_t i = k % frame.aovs.size();
        const std::string err = frame.fromHydra
                                    ? writeHydraBuffer(images[i], frame.aovs[i], paths[k])
                                    : writeAovImage(images[i], frame.aovs[i], paths[k]);
        if (!err.empty()) return fail(err);
        if (!a.quiet) std::printf("wrote %s (%s)\n", paths[k].c_str(), aovName(frame.aovs[i]));
    }
    if (!a.quiet)
        std::printf("merged %zu tile(s) of a %dx%d frame, %d spp\n", a.tiles.size(),
                    frame.imageWidth, frame.imageHeight, frame.samplesPerPixel);
    return 0;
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
        int frame = 1;
        const int rc = renderScene(scene, m, demo.gltfPath,
                                   std::string("demo ") + shadingModeName(mode), &frame);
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

// Render options after `--` (of dermis farm submit) checked by the render command's parser.
std::string checkRenderArgs(const std::vector<std::string>& args) {
    CLI::App app("check", "dermis");
    cli::configure(app, "dermis");
    Args a;
    addRenderCommand(app, a);
    std::vector<std::string> argv{"dermis", "render", "scene.gltf", "-o", "tile.exr"};
    argv.insert(argv.end(), args.begin(), args.end());
    std::vector<char*> ptrs;
    for (std::string& s : argv)
        ptrs.push_back(s.data());
    try {
        app.parse(int(ptrs.size()), ptrs.data());
    } catch (const CLI::ParseError& e) {
        return e.what();
    }
    return {};
}

void addFarmCommand(CLI::App& app, FarmSubmit& job, std::string& resubmitDir) {
    CLI::App* farm = app.add_subcommand(
        "farm", "Renders frames and tiles on a Slurm cluster: a job array (a task per tile of "
                "each frame) and a merge job after it.");
    farm->require_subcommand(1);
    CLI::App* submit = farm->add_subcommand(
        "submit", "Writes the job scripts and submits them with sbatch; render options go "
                  "after -- (dermis farm submit SCENE -o OUT.####.exr --tiles 4 -- --spp 256).");
    submit->add_option("scene", job.scenes, "SCENE.gltf, .glb or a USD stage; several: frames")
        ->required();
    submit
        ->add_option("-o,--output", job.out,
                     "OUT.png, .jpg or .exr of each frame; #### is the frame number")
        ->required();
    submit
        ->add_option("--camera", job.cameras,
                     "glTF: cameras of each scene, one frame each, as dermis render --camera; "
                     "USD: the camera prim")
        ->delimiter(',');
    addFramesOption(*submit, job.timeCodes,
                    "USD: the stage's time codes, one frame each (1-48,60)");
    submit->add_option("--hdrender", job.hdrenderExe,
                       "USD: the dermis-hdrender the tasks run (default: beside dermis)");
    submit->add_option("--first-frame", job.firstFrame, "number of the first frame");
    submit->add_option("--tiles", job.tiles, "tiles per frame, one task each")
        ->check(CLI::Range(1, 4096));
    submit->add_option("--dir", job.dir, "folder of the job's scripts, tiles and logs");
    submit->add_option("--cpus-per-task", job.cpusPerTask, "cores per task (its threads)")
        ->check(CLI::Range(1, 4096));
    submit->add_option("--partition", job.partition, "Slurm partition");
    submit->add_option("--account", job.account, "Slurm account");
    submit->add_option("--time", job.timeLimit, "Slurm time limit per task and of the merge");
    submit->add_option("--sbatch-arg", job.sbatchArgs,
                       "another sbatch option for both scripts (repeatable), e.g. --qos=high");
    submit->add_flag("--no-submit{false}", job.submit,
                     "write the scripts and print the sbatch commands, submit nothing");
    CLI::App* resubmit = farm->add_subcommand(
        "resubmit", "Submits again the tasks of a job whose tiles are missing (failed, "
                    "cancelled), and a merge after them.");
    resubmit->add_option("dir", resubmitDir, "the job's folder (--dir of submit)")->required();
    resubmit->add_flag("--no-submit{false}", job.submit, "print the sbatch commands only");
}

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
    CLI::App* merge = app.add_subcommand(
        "merge", "Assembles the tile files of a frame (dermis render --tile) into its images, "
                 "bit for bit those one process writes; never overwrites an output.");
    merge->add_option("tiles", a.tiles, "TILE.exr files of one frame")->required();
    merge
        ->add_option("-o,--output", a.mergeOutputs,
                     "OUT.png, .jpg or .exr (the first AOV; others to OUT's name + .AOV); "
                     "repeat for several formats (-o f.exr -o f.png)")
        ->required();
    merge->add_flag("-q,--quiet", a.quiet, "no summary");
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
    FarmSubmit job;
    std::string resubmitDir;
    addFarmCommand(app, job, resubmitDir);
    // `dermis farm submit ... -- RENDER OPTIONS`: what follows -- is the tasks'.
    int ownArgs = argc;
    if (argc > 1 && std::string(argv[1]) == "farm")
        for (int i = 2; i < argc; ++i)
            if (std::string(argv[i]) == "--") {
                ownArgs = i;
                job.renderArgs.assign(argv + i + 1, argv + argc);
                break;
            }
    if (const int status = cli::parse(app, ownArgs, argv); status >= 0) return status;
    if (app.got_subcommand("farm")) {
        job.dermisExe = fs::canonical("/proc/self/exe").string();
        if (!resubmitDir.empty()) return farmResubmit(resubmitDir, job.submit);
        return farmSubmit(job, checkRenderArgs);
    }
    if (app.got_subcommand("render")) return cmdRender(a);
    if (app.got_subcommand("merge")) return cmdMerge(a);
    return cmdDemo(a);
}
