// dermis-preprocess: turns captures or detail normal maps into the maps the
// renderer reads. Argument parsing only; the work is in jobs.h.
#include "core/log.h"
#include "jobs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <unistd.h>
#include <vector>

using namespace dermis;

namespace {

constexpr int kExitOk = 0, kExitFailed = 1, kExitUsage = 2;

const char* kUsage =
    R"(usage: dermis-preprocess <command> [options]

commands:
  photometric --input DIR -o OUTDIR [--image ROLE=PATH]... [--view x,y,z]
              [--dark-threshold f] [--clip f] [--color-space NAME] [--png16] [--force]
      Per-channel diffuse normals, specular normal, albedo and specular albedo from
      a polarised spherical-gradient capture. DIR holds cross_c, cross_x, cross_y,
      cross_z (and optionally parallel_c..parallel_z, view) in any format
      OpenImageIO reads; --image ROLE=PATH gives one image directly (ROLE as those
      names). 8/16-bit images are read as sRGB unless --color-space says otherwise.
      --dark-threshold: fraction of the robust maximum below which a pixel is
      masked (default 0.02). --clip: value at which an input counts as clipped
      (default 0.999 for 8/16-bit inputs, none for float).
  synthesize [--route convolution] --normal MAP --texel-mm f [--charts MAP] -o OUTDIR
             [--png16] [--force]
      Per-channel normal maps from a detail normal map convolved with skin's
      diffusion profile (d'Eon & Luebke 2007); texel size in mm.
  synthesize --route simulate --normal MAP --texel-mm f [--spp N] [--seed S] -o OUTDIR
      The map's relief as a flat patch of skin, rendered by the random-walk
      reference under the four gradient patterns (in texture space), then
      photometric stereo. The manifest gives each channel's angle to the
      convolution with the walk's own measured profile. For patches (up to
      1024x1024 texels); --spp samples per texel (default 512).
  synthesize --route simulate --mesh FILE.gltf|.glb [--size N] [--units-per-mm f]
             [--spp N] [--seed S] -o OUTDIR
      The same for a whole closed mesh, in its UV space (N x N texels, default
      256; --units-per-mm default 0.001, glTF's metres): tangent-space maps.
  fuse --measured MAP --mesh-normals MAP [--charts MAP] --sigma f -o OUT [--force]
      Replaces the measured map's low frequencies by the mesh's (Nehab et al.
      2005); sigma in texels; OUT ends in .exr (float) or .png (16-bit).
  bake --mesh FILE.gltf|.glb -o OUTDIR [--mesh-name NAME] [--size N | --width W --height H]
       [--padding N] [--source SCAN.gltf [--max-distance f]] [--png16] [--force]
      The mesh's normals (normal_mesh), positions, tangents, mean curvature and
      chart ids in its UV space (default 1024x1024, 4 texels of padding around
      charts). Every mesh with uvs goes into one atlas unless --mesh-name picks
      one. --png16 applies to normal_mesh; the others are float EXR.
      --source: normals and positions traced (Embree) from another mesh of the
      same surface, e.g. a finer scan, within --max-distance (scene units,
      default 16 texels) along the mesh's normals.
  asset --mesh FILE.gltf|.glb --maps DIR -o OUT.gltf [--usda OUT.usda]
        [--albedo P] [--normal-r P] [--normal-g P] [--normal-b P] [--specular-normal P]
        [--specular-albedo P] [--specular-intensity f] [--roughness f] [--ior f]
        [--units-per-mm f] [--subdivision none|catmullClark|loop|bilinear]
        [--object-space] [--force]
      An asset that renders the maps: the mesh's glTF with every material shaded
      as skin (DERMIS_materials_skin) and, with --usda, the meshes in USD with a
      UsdPreviewSurface carrying the DermisSkinAPI inputs. DIR is searched for
      normal_r/g/b, normal_specular (else normal_mesh), albedo_diffuse and
      albedo_specular (.exr or .png); the options name maps one by one.

Normal maps in 8/16-bit files are 0.5 n + 0.5; chart maps hold a chart id per
texel (float: -1 = empty; 8/16-bit: 0 = empty). Outputs are float EXR unless
--png16 (normals 0.5 n + 0.5, colour sRGB). Each run writes a manifest and
skips the work when its inputs and parameters are unchanged (--force recomputes).
Exit status: 0 done or up to date, 1 failed, 2 bad arguments or not built yet.
)";

int usageError(const std::string& message) {
    std::fprintf(stderr, "dermis-preprocess: %s\n(run 'dermis-preprocess --help' for usage)\n",
                 message.c_str());
    return kExitUsage;
}

struct Args {
    std::map<std::string, std::vector<std::string>> values;
    std::set<std::string> flags;
    bool has(const std::string& k) const { return values.count(k) > 0; }
    std::string get(const std::string& k) const { return has(k) ? values.at(k).back() : ""; }
};

// --name value, --name=value, -o value. Unknown options are errors.
bool parseArgs(int argc, char** argv, const std::set<std::string>& valueOptions,
               const std::set<std::string>& flagOptions, Args& out, std::string& error) {
    for (int i = 2; i < argc; ++i) {
        std::string arg = argv[i], value;
        if (arg == "-o") arg = "--output";
        const size_t eq = arg.find('=');
        const bool inlineValue = arg.rfind("--", 0) == 0 && eq != std::string::npos;
        if (inlineValue) {
            value = arg.substr(eq + 1);
            arg = arg.substr(0, eq);
        }
        if (flagOptions.count(arg) && !inlineValue) {
            out.flags.insert(arg);
        } else if (valueOptions.count(arg)) {
            if (!inlineValue) {
                if (i + 1 >= argc) {
                    error = "option " + arg + " needs a value";
                    return false;
                }
                value = argv[++i];
            }
            out.values[arg].push_back(value);
        } else {
            error = "unknown argument '" + std::string(argv[i]) + "' for " + argv[1];
            return false;
        }
    }
    return true;
}

bool parseFloat(const std::string& s, float& out) {
    if (s.empty()) return false;
    char* end = nullptr;
    const float v = std::strtof(s.c_str(), &end);
    if (end != s.c_str() + s.size() || !std::isfinite(v)) return false;
    out = v;
    return true;
}

bool parseVec3(const std::string& s, Vec3& out) {
    const size_t a = s.find(','), b = a == std::string::npos ? a : s.find(',', a + 1);
    if (b == std::string::npos) return false;
    return parseFloat(s.substr(0, a), out.x) && parseFloat(s.substr(a + 1, b - a - 1), out.y) &&
           parseFloat(s.substr(b + 1), out.z);
}

// A float option; `error` is set when present but not a number.
bool optionalFloat(const Args& args, const std::string& name, float& out, std::string& error) {
    if (!args.has(name)) return false;
    if (!parseFloat(args.get(name), out))
        error = name + " needs a number, got '" + args.get(name) + "'";
    return error.empty();
}

// One line rewritten in place while a stage runs, only on a terminal.
ProgressFn terminalProgress() {
    if (!isatty(STDERR_FILENO)) return {};
    auto last = std::make_shared<std::pair<std::string, int>>("", -1);
    return [last](const std::string& stage, double fraction) {
        const int percent = int(std::lround(std::clamp(fraction, 0.0, 1.0) * 100.0));
        if (stage == last->first && percent == last->second) return;
        *last = {stage, percent};
        std::fprintf(stderr, "\r\033[Kdermis-preprocess: %s %3d%%%s", stage.c_str(), percent,
                     percent == 100 ? "\n" : "");
    };
}

int report(const JobOutcome& outcome) {
    for (const std::string& e : outcome.errors)
        std::fprintf(stderr, "dermis-preprocess: error: %s\n", e.c_str());
    if (!outcome.ok) {
        std::fprintf(stderr, "dermis-preprocess: nothing written%s\n",
                     outcome.written.empty() ? "" : " but partial outputs (no manifest)");
        return kExitFailed;
    }
    if (!outcome.skipped)
        for (const std::string& p : outcome.written)
            std::printf("wrote %s\n", p.c_str());
    return kExitOk;
}

int runPhotometric(int argc, char** argv) {
    Args args;
    std::string error;
    if (!parseArgs(argc, argv,
                   {"--input", "--output", "--image", "--view", "--dark-threshold", "--clip",
                    "--color-space"},
                   {"--png16", "--force"}, args, error))
        return usageError(error);
    PhotometricJob job;
    job.inputDir = args.get("--input");
    job.outputDir = args.get("--output");
    job.colorSpace = args.get("--color-space");
    job.png16 = args.flags.count("--png16") > 0;
    job.force = args.flags.count("--force") > 0;
    if (args.has("--image"))
        for (const std::string& item : args.values.at("--image")) {
            const size_t eq = item.find('=');
            const std::string role = item.substr(0, eq == std::string::npos ? 0 : eq);
            const std::string path = eq == std::string::npos ? "" : item.substr(eq + 1);
            std::string* slot = role == "view" ? &job.paths.view : nullptr;
            for (int p = 0; p < kPatternCount; ++p) {
                if (role == std::string("cross_") + kPatternNames[p]) slot = &job.paths.cross[p];
                if (role == std::string("parallel_") + kPatternNames[p])
                    slot = &job.paths.parallel[p];
            }
            if (!slot || path.empty())
                return usageError("--image needs ROLE=PATH with ROLE one of cross_c..cross_z, "
                                  "parallel_c..parallel_z, view; got '" +
                                  item + "'");
            *slot = path;
        }
    if (job.inputDir.empty() && !args.has("--image"))
        return usageError("photometric needs --input DIR (or --image ROLE=PATH)");
    if (job.outputDir.empty()) return usageError("photometric needs -o OUTDIR");
    if (args.has("--view") && !parseVec3(args.get("--view"), job.params.view))
        return usageError("--view needs x,y,z, got '" + args.get("--view") + "'");
    float clip = 0.0f;
    optionalFloat(args, "--dark-threshold", job.params.darkThreshold, error);
    if (optionalFloat(args, "--clip", clip, error)) job.clipLevel = clip;
    if (!error.empty()) return usageError(error);
    return report(runPhotometricJob(job, terminalProgress()));
}

bool optionalInt(const Args& args, const std::string& key, int lo, int hi, int& out,
                 std::string& error);

int runSynthesize(int argc, char** argv) {
    Args args;
    std::string error;
    if (!parseArgs(argc, argv,
                   {"--route", "--normal", "--texel-mm", "--charts", "--output", "--spp", "--seed",
                    "--mesh", "--size", "--units-per-mm"},
                   {"--png16", "--force"}, args, error))
        return usageError(error);
    const std::string route = args.has("--route") ? args.get("--route") : "convolution";
    if (route != "convolution" && route != "simulate")
        return usageError("--route is 'convolution' or 'simulate', got '" + route + "'");
    SynthesizeJob job;
    job.route = route;
    int seed = 1;
    if (!optionalInt(args, "--spp", 1, 1 << 20, job.samplesPerTexel, error) ||
        !optionalInt(args, "--seed", 0, 1 << 30, seed, error))
        return usageError(error);
    job.seed = uint64_t(seed);
    job.normalMap = args.get("--normal");
    job.mesh = args.get("--mesh");
    job.chartMap = args.get("--charts");
    job.outputDir = args.get("--output");
    job.png16 = args.flags.count("--png16") > 0;
    job.force = args.flags.count("--force") > 0;
    if (!job.mesh.empty() && route != "simulate")
        return usageError("--mesh is for --route simulate");
    if (!job.mesh.empty() && !job.normalMap.empty())
        return usageError("synthesize takes --normal MAP or --mesh FILE, not both");
    if (job.outputDir.empty()) return usageError("synthesize needs -o OUTDIR");
    if (!job.mesh.empty()) {
        if (!optionalInt(args, "--size", 8, 1024, job.size, error)) return usageError(error);
        // optionalFloat is false when the option is absent (the default stands) or bad.
        optionalFloat(args, "--units-per-mm", job.unitsPerMm, error);
        if (!error.empty() || !(job.unitsPerMm > 0.0f))
            return usageError(error.empty() ? "--units-per-mm needs a number > 0" : error);
        return report(runSynthesizeJob(job, terminalProgress()));
    }
    if (job.normalMap.empty()) return usageError("synthesize needs --normal MAP");
    if (!optionalFloat(args, "--texel-mm", job.texelMm, error) || !(job.texelMm > 0.0f))
        return usageError(error.empty() ? "synthesize needs --texel-mm f (> 0)" : error);
    return report(runSynthesizeJob(job, terminalProgress()));
}

// A whole-number option in [lo, hi]; `error` is set when present but not one.
bool optionalInt(const Args& args, const std::string& key, int lo, int hi, int& out,
                 std::string& error) {
    if (!args.has(key)) return true;
    const std::string v = args.get(key);
    char* end = nullptr;
    const long n = std::strtol(v.c_str(), &end, 10);
    if (v.empty() || end != v.c_str() + v.size() || n < lo || n > hi) {
        error = key + " needs a whole number from " + std::to_string(lo) + " to " +
                std::to_string(hi) + ", got '" + v + "'";
        return false;
    }
    out = int(n);
    return true;
}

int runBake(int argc, char** argv) {
    Args args;
    std::string error;
    if (!parseArgs(argc, argv,
                   {"--mesh", "--mesh-name", "--size", "--width", "--height", "--padding",
                    "--output", "--source", "--max-distance"},
                   {"--png16", "--force"}, args, error))
        return usageError(error);
    BakeJob job;
    job.mesh = args.get("--mesh");
    job.meshName = args.get("--mesh-name");
    job.outputDir = args.get("--output");
    job.png16 = args.flags.count("--png16") > 0;
    job.force = args.flags.count("--force") > 0;
    if (job.mesh.empty()) return usageError("bake needs --mesh FILE.gltf");
    if (job.outputDir.empty()) return usageError("bake needs -o OUTDIR");
    int size = 0;
    if (!optionalInt(args, "--size", 1, 32768, size, error) ||
        !optionalInt(args, "--width", 1, 32768, job.width, error) ||
        !optionalInt(args, "--height", 1, 32768, job.height, error) ||
        !optionalInt(args, "--padding", 0, 1024, job.padding, error))
        return usageError(error);
    if (size > 0) job.width = job.height = size;
    job.source = args.get("--source");
    optionalFloat(args, "--max-distance", job.maxDistance, error);
    if (!error.empty() || job.maxDistance < 0 || !std::isfinite(job.maxDistance))
        return usageError(error.empty() ? "--max-distance needs a number >= 0" : error);
    return report(runBakeJob(job, terminalProgress()));
}

int runAsset(int argc, char** argv) {
    Args args;
    std::string error;
    if (!parseArgs(argc, argv,
                   {"--mesh", "--maps", "--output", "--usda", "--albedo", "--normal-r",
                    "--normal-g", "--normal-b", "--specular-normal", "--specular-albedo",
                    "--specular-intensity", "--roughness", "--ior", "--units-per-mm",
                    "--subdivision"},
                   {"--object-space", "--force"}, args, error))
        return usageError(error);
    AssetJob job;
    job.mesh = args.get("--mesh");
    job.mapsDir = args.get("--maps");
    job.outputGltf = args.get("--output");
    job.outputUsda = args.get("--usda");
    job.maps.albedo = args.get("--albedo");
    job.maps.normalR = args.get("--normal-r");
    job.maps.normalG = args.get("--normal-g");
    job.maps.normalB = args.get("--normal-b");
    job.maps.specularNormal = args.get("--specular-normal");
    job.maps.specularIntensity = args.get("--specular-albedo");
    job.params.objectSpaceNormals = args.flags.count("--object-space") > 0;
    if (args.has("--subdivision")) job.params.subdivisionScheme = args.get("--subdivision");
    job.force = args.flags.count("--force") > 0;
    if (job.mesh.empty()) return usageError("asset needs --mesh FILE.gltf");
    if (job.outputGltf.empty()) return usageError("asset needs -o OUT.gltf");
    optionalFloat(args, "--specular-intensity", job.params.specularIntensity, error);
    optionalFloat(args, "--roughness", job.params.roughness, error);
    optionalFloat(args, "--ior", job.params.ior, error);
    optionalFloat(args, "--units-per-mm", job.params.unitsPerMm, error);
    if (!error.empty()) return usageError(error);
    return report(runAssetJob(job));
}

int runFuse(int argc, char** argv) {
    Args args;
    std::string error;
    if (!parseArgs(argc, argv, {"--measured", "--mesh-normals", "--charts", "--sigma", "--output"},
                   {"--force"}, args, error))
        return usageError(error);
    FuseJob job;
    job.measured = args.get("--measured");
    job.meshNormals = args.get("--mesh-normals");
    job.chartMap = args.get("--charts");
    job.output = args.get("--output");
    job.force = args.flags.count("--force") > 0;
    if (job.measured.empty() || job.meshNormals.empty())
        return usageError("fuse needs --measured MAP and --mesh-normals MAP");
    if (job.output.empty()) return usageError("fuse needs -o OUT");
    if (!optionalFloat(args, "--sigma", job.sigma, error) || !(job.sigma > 0.0f))
        return usageError(error.empty() ? "fuse needs --sigma f (texels, > 0)" : error);
    return report(runFuseJob(job, terminalProgress()));
}

} // namespace

int main(int argc, char** argv) {
    setLogSink([](LogLevel level, const std::string& m) {
        if (level == LogLevel::Debug) return;
        std::fprintf(stderr, "dermis-preprocess: %s%s\n",
                     level == LogLevel::Error     ? "error: "
                     : level == LogLevel::Warning ? "warning: "
                                                  : "",
                     m.c_str());
    });
    if (argc < 2) {
        std::fputs(kUsage, stderr);
        return kExitUsage;
    }
    const std::string command = argv[1];
    if (command == "-h" || command == "--help" || command == "help") {
        std::fputs(kUsage, stdout);
        return kExitOk;
    }
    for (int i = 2; i < argc; ++i)
        if (std::string(argv[i]) == "-h" || std::string(argv[i]) == "--help") {
            std::fputs(kUsage, stdout);
            return kExitOk;
        }
    // Commands still to come hook in here.
    const std::map<std::string, std::function<int(int, char**)>> commands = {
        {"photometric", runPhotometric},
        {"synthesize", runSynthesize},
        {"fuse", runFuse},
        {"bake", runBake},
        {"asset", runAsset},
    };
    const auto it = commands.find(command);
    if (it == commands.end()) return usageError("unknown command '" + command + "'");
    return it->second(argc, argv);
}
