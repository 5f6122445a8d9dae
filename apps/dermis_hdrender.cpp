// dermis-hdrender: renders a USD stage headlessly (no GL) through the real
// Hydra pipeline: UsdImagingDelegate (or the scene-index path) -> render index
// -> a render task executing the renderer's render pass with AOV bindings ->
// HdEngine, repeated until the render converges. Any installed render
// delegate works (--renderer Embree); Dermis is the default.
//
//   dermis-hdrender STAGE.usda -o OUT.(exr|png) [options]   (--help lists them)
#include "cli_common.h"

#include "core/cli.h"
#include "core/image.h"
#include "core/metrics.h"
#include "render/film.h"
#include "render/output.h"
#include "render/tile_file.h"

#include "plugin/products.h"
#include "plugin/translate.h"

#include "pxr/base/gf/frustum.h"
#include "pxr/base/gf/matrix4d.h"
#include "pxr/base/gf/vec4f.h"
#include "pxr/base/tf/diagnostic.h"
#include "pxr/base/tf/stringUtils.h"
#include "pxr/imaging/cameraUtil/framing.h"
#include "pxr/imaging/hd/camera.h"
#include "pxr/imaging/hd/engine.h"
#include "pxr/imaging/hd/perfLog.h"
#include "pxr/imaging/hd/pluginRenderDelegateUniqueHandle.h"
#include "pxr/imaging/hd/renderBuffer.h"
#include "pxr/imaging/hd/renderDelegate.h"
#include "pxr/imaging/hd/renderIndex.h"
#include "pxr/imaging/hd/renderPass.h"
#include "pxr/imaging/hd/renderPassState.h"
#include "pxr/imaging/hd/rendererPlugin.h"
#include "pxr/imaging/hd/rendererPluginRegistry.h"
#include "pxr/imaging/hd/task.h"
#include "pxr/imaging/hd/tokens.h"
#include "pxr/imaging/hdsi/legacyDisplayStyleOverrideSceneIndex.h"
#include "pxr/imaging/hdsi/sceneGlobalsSceneIndex.h"
#include "pxr/imaging/hf/pluginDesc.h"
#include "pxr/usd/sdf/layer.h"
#include "pxr/usd/usd/editContext.h"
#include "pxr/usd/usd/primRange.h"
#include "pxr/usd/usd/stage.h"
#include "pxr/usd/usdGeom/bboxCache.h"
#include "pxr/usd/usdGeom/camera.h"
#include "pxr/usd/usdGeom/gprim.h"
#include "pxr/usd/usdGeom/imageable.h"
#include "pxr/usd/usdGeom/metrics.h"
#include "pxr/usd/usdGeom/xformable.h"
#include "pxr/usd/usdRender/settings.h"
#include "pxr/usd/usdRender/spec.h"
#include "pxr/usd/usdRender/tokens.h"
#include "pxr/usdImaging/usdImaging/delegate.h"
#include "pxr/usdImaging/usdImaging/sceneIndices.h"
#include "pxr/usdImaging/usdImaging/stageSceneIndex.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <random>
#include <sstream>
#include <thread>

PXR_NAMESPACE_USING_DIRECTIVE

namespace fs = std::filesystem;

namespace {

struct Options {
    std::string stage, out, camera, renderer = "Dermis", edit, compare;
    std::string renderSettings; // a UsdRenderSettings prim: render its products
    int width = 512, height = 0, refine = 0, stress = 0;
    double tolerance = 0.01, timeout = 600;
    bool sceneIndex = false, printStats = false;
    bool productsByDelegate = false; // --settings: the delegate renders and writes them
    std::vector<std::string> aovs{"color"};
    std::vector<std::pair<std::string, std::string>> settings;
    std::vector<int> frames; // time codes; empty: the default time
    std::string tile;        // "I/N"
    std::vector<int> crop;   // x0, y0, x1, y1
    bool tiled() const { return !tile.empty() || !crop.empty(); }
    // A render product's framing (--settings): its pixel aspect, its conform policy, and its
    // data window in pixels (empty: the whole image).
    float pixelAspect = 1;
    CameraUtilConformWindowPolicy windowPolicy = CameraUtilFit;
    dermis::PixelWindow productWindow;
};

int fail(const std::string& msg) {
    std::fprintf(stderr, "dermis-hdrender: %s\n", msg.c_str());
    return 2;
}

// The command line (core/cli.h): returns -1 to go on, else the exit status.
int parseArgs(int argc, char** argv, Options* o) {
    CLI::App app("dermis-hdrender: renders a USD stage headlessly (no GL) through the real Hydra "
                 "pipeline, with any installed render delegate.",
                 "dermis-hdrender");
    dermis::cli::configure(app, "dermis-hdrender");
    app.footer("EXR files hold the render buffers as they are (depth in Hydra's [0,1] NDC "
               "convention); PNG goes through the engine's display transform. The stage's "
               "metersPerUnit is passed as dermis:metersPerUnit unless --setting gives it.");
    app.add_option("stage", o->stage, "STAGE.usd, .usda or .usdc")->required();
    app.add_option("-o,--output", o->out,
                   "OUT.exr or OUT.png (the first AOV); required unless --settings");
    app.add_option("--settings", o->renderSettings,
                   "a UsdRenderSettings prim (/Render/Settings): render each of its products "
                   "with its camera, resolution, pixel aspect, data window and render vars to "
                   "the product's file (an EXR of a layer per var); its dermis: attributes are "
                   "render settings");
    app.add_flag("--products-by-delegate", o->productsByDelegate,
                 "with --settings: bind no AOVs and make the settings prim the active one (the "
                 "scene-index path), so that the delegate renders and writes each product "
                 "itself, as a batch host that drives the render through the settings prim "
                 "sees it")
        ->needs("--settings");
    dermis::addFramesOption(
        app, o->frames,
        "render these time codes, one image each (1-48,60); #### in -o is the frame");
    dermis::addTileOptions(app, o->tile, o->crop, " (needs a camera prim)");
    app.add_option("--camera", o->camera,
                   "camera prim (default: the first camera; none: framed automatically)");
    app.add_option("--width", o->width, "image width")->check(CLI::Range(1, 16384));
    app.add_option("--height", o->height, "image height (default: the camera's aspect)")
        ->check(CLI::Range(1, 16384));
    app.add_option_function<int>(
           "--spp",
           [o](int n) {
               o->settings.emplace_back(
                   HdRenderSettingsTokens->convergedSamplesPerPixel.GetString(), std::to_string(n));
           },
           "samples per pixel (convergedSamplesPerPixel)")
        ->check(CLI::Range(1, 1 << 24));
    app.add_option("--aov", o->aovs,
                   "color, depth, normal, primId, instanceId, elementId, albedo, primvars:NAME; "
                   "the first to OUT, others to OUT's name + .AOV")
        ->delimiter(',');
    app.add_option("--renderer", o->renderer, "render delegate display name or plugin id");
    app.add_option_function<std::vector<std::string>>(
           "--setting",
           [o](const std::vector<std::string>& items) {
               for (const std::string& v : items)
                   o->settings.emplace_back(v.substr(0, v.find('=')), v.substr(v.find('=') + 1));
           },
           "a render setting KEY=VALUE (bool, int, float or string), repeatable")
        ->check(CLI::Validator(
            [](std::string& v) {
                return v.find('=') == std::string::npos || v.front() == '='
                           ? std::string("needs KEY=VALUE")
                           : std::string();
            },
            "KEY=VALUE"));
    for (const char* k : {"--seed", "--threads"})
        app.add_option_function<int>(
               k,
               [o, k](int n) {
                   o->settings.emplace_back(std::string(k) == "--seed" ? "dermis:seed"
                                                                       : "dermis:threads",
                                            std::to_string(n));
               },
               std::string(k) == "--seed" ? "dermis:seed" : "dermis:threads")
            ->check(CLI::Range(0, 1 << 30));
    app.add_option("--refine", o->refine, "subdivision refine level fallback")
        ->check(CLI::Range(0, 8));
    app.add_option("--edit", o->edit,
                   "then apply LAYER.usda as a stronger sublayer and render again to OUT's name "
                   "+ .edited");
    app.add_option("--compare", o->compare,
                   "compare the first AOV with REF.exr (RMSE); beyond --tolerance write OUT's "
                   "name + .diff.exr and exit 1");
    app.add_option("--tolerance", o->tolerance, "for --compare")->check(CLI::NonNegativeNumber);
    app.add_flag("--scene-index", o->sceneIndex,
                 "UsdImagingStageSceneIndex instead of UsdImagingDelegate");
    app.add_flag("--print-stats", o->printStats,
                 "print every render stat the delegate gives, a 'stat NAME = VALUE' line each");
    app.add_option("--stress", o->stress,
                   "N random cycles of edit (move, hide, show a prim), Pause, Resume, Stop, "
                   "Restart and render steps; then the converged image must equal a fresh "
                   "render of the final stage (exit 1 if an edit was lost)")
        ->check(CLI::Range(1, 1000000));
    app.add_option("--timeout", o->timeout, "give up a render after this long (seconds)")
        ->check(CLI::NonNegativeNumber);
    return dermis::cli::parse(app, argc, argv);
}

// "true"/"false" -> bool, whole numbers -> int, other numbers -> float, else string.
VtValue settingValue(const std::string& s) {
    if (s == "true") return VtValue(true);
    if (s == "false") return VtValue(false);
    char* end = nullptr;
    const long long i = std::strtoll(s.c_str(), &end, 10);
    if (!s.empty() && *end == 0 && i >= INT32_MIN && i <= INT32_MAX) return VtValue(int(i));
    const double d = std::strtod(s.c_str(), &end);
    if (!s.empty() && *end == 0) return VtValue(float(d));
    return VtValue(s);
}

// "out.png" + "edited" -> "out.edited.png".
std::string withSuffix(const std::string& path, const std::string& suffix,
                       const std::string& ext = "") {
    const fs::path p(path);
    return (p.parent_path() /
            (p.stem().string() + "." + suffix + (ext.empty() ? p.extension().string() : ext)))
        .string();
}

// A pass state that can also carry free-camera matrices (no camera prim).
class HarnessPassState final : public HdRenderPassState {
  public:
    bool freeCamera = false;
    GfMatrix4d view{1.0}, proj{1.0};
    GfMatrix4d GetWorldToViewMatrix() const override {
        return freeCamera ? view : HdRenderPassState::GetWorldToViewMatrix();
    }
    GfMatrix4d GetProjectionMatrix() const override {
        if (!freeCamera) return HdRenderPassState::GetProjectionMatrix();
        return GetFraming().ApplyToProjectionMatrix(proj, CameraUtilFit);
    }
};

// The one task of the harness: executes the delegate's render pass with the
// harness's AOV bindings (what HdxRenderTask does, without hdx and GL).
class RenderTask final : public HdTask {
  public:
    RenderTask(HdRenderIndex* index, const SdfPath& id, const TfToken& repr)
        : HdTask(id), _index(index), _repr(repr) {}
    SdfPath camera;
    std::shared_ptr<HarnessPassState> state = std::make_shared<HarnessPassState>();

    void Sync(HdSceneDelegate*, HdTaskContext*, HdDirtyBits* bits) override {
        if (!_pass) {
            HdRprimCollection col(HdTokens->geometry, HdReprSelector(_repr));
            col.SetRootPath(SdfPath::AbsoluteRootPath());
            _pass = _index->GetRenderDelegate()->CreateRenderPass(_index, col);
        }
        _pass->Sync();
        *bits = HdChangeTracker::Clean;
    }
    void Prepare(HdTaskContext*, HdRenderIndex* index) override {
        if (!camera.IsEmpty())
            state->SetCamera(
                static_cast<const HdCamera*>(index->GetSprim(HdPrimTypeTokens->camera, camera)));
        state->Prepare(index->GetResourceRegistry());
    }
    void Execute(HdTaskContext*) override { _pass->Execute(state, GetRenderTags()); }
    const TfTokenVector& GetRenderTags() const override { return _tags; }
    bool IsConverged() const { return _pass && _pass->IsConverged(); }

  private:
    HdRenderIndex* _index;
    TfToken _repr;
    HdRenderPassSharedPtr _pass;
    TfTokenVector _tags{HdRenderTagTokens->geometry, HdRenderTagTokens->render};
};

// Camera framing the stage's bounds from the front, 24 degrees above (the up axis kept up).
void frameStage(const UsdStageRefPtr& stage, double aspect, GfMatrix4d* view, GfMatrix4d* proj) {
    UsdGeomBBoxCache cache(UsdTimeCode::Default(),
                           {UsdGeomTokens->default_, UsdGeomTokens->render, UsdGeomTokens->proxy},
                           true);
    GfRange3d box = cache.ComputeWorldBound(stage->GetPseudoRoot()).ComputeAlignedRange();
    if (box.IsEmpty()) box = GfRange3d(GfVec3d(-1), GfVec3d(1));
    const GfVec3d center = box.GetMidpoint();
    const double radius = std::max(0.5 * box.GetSize().GetLength(), 1e-6);
    const bool zUp = UsdGeomGetStageUpAxis(stage) == UsdGeomTokens->z;
    const GfVec3d up = zUp ? GfVec3d(0, 0, 1) : GfVec3d(0, 1, 0);
    const GfVec3d dir =
        zUp ? GfVec3d(0, -1, 0.45).GetNormalized() : GfVec3d(0, 0.45, 1).GetNormalized();
    const double fov = 30, dist = radius / std::sin(0.5 * fov * M_PI / 180) * 1.05;
    view->SetLookAt(center + dir * dist, center, up);
    GfFrustum f;
    f.SetPerspective(fov, aspect, dist * 1e-3, dist * 1e3);
    *proj = f.ComputeProjectionMatrix();
}

struct Harness {
    Options opt;
    UsdStageRefPtr stage;
    SdfLayerRefPtr edits;
    HdPluginRenderDelegateUniqueHandle delegate;
    std::unique_ptr<HdRenderIndex> index;
    std::unique_ptr<UsdImagingDelegate> sceneDelegate;
    UsdImagingSceneIndices sceneIndices;
    HdSceneIndexBaseRefPtr terminal;
    std::shared_ptr<RenderTask> task;
    std::vector<HdRenderBuffer*> buffers;
    HdEngine engine;
    dermis::PixelWindow window; // of the frame that this process renders (--tile, --crop)
    int tileIndex = -1, tileCount = 0;
    UsdRenderSpec spec; // --settings: the products to render

    ~Harness() {
        task.reset();
        sceneDelegate.reset();
        if (index && terminal) index->RemoveSceneIndex(terminal);
        index.reset();
        for (HdRenderBuffer* b : buffers)
            delegate->DestroyBprim(b);
    }

    std::string pluginId() const {
        HfPluginDescVector descs;
        HdRendererPluginRegistry::GetInstance().GetPluginDescs(&descs);
        std::string names;
        for (const HfPluginDesc& d : descs) {
            if (d.displayName == opt.renderer || d.id.GetString() == opt.renderer)
                return d.id.GetString();
            names += (names.empty() ? "" : ", ") + d.displayName;
        }
        std::fprintf(
            stderr,
            "dermis-hdrender: no renderer '%s' (installed: %s; is PXR_PLUGINPATH_NAME set?)\n",
            opt.renderer.c_str(), names.empty() ? "none" : names.c_str());
        return {};
    }

    std::string setUp() {
        stage = UsdStage::Open(opt.stage);
        if (!stage) return "cannot open stage '" + opt.stage + "'";
        // Inserted before population so that edits made into it later only
        // dirty what they touch.
        edits = SdfLayer::CreateAnonymous("dermis_hdrender_edits.usda");
        stage->GetSessionLayer()->InsertSubLayerPath(edits->GetIdentifier(), 0);
        const std::string id = pluginId();
        if (id.empty()) return "renderer not found";
        HdRenderSettingsMap settings;
        // The stage's units (skin scatters in millimetres), unless the command line says.
        settings[TfToken("dermis:metersPerUnit")] =
            VtValue(double(UsdGeomGetStageMetersPerUnit(stage)));
        if (!opt.renderSettings.empty()) {
            const SdfPath path = SdfPath::IsValidPathString(opt.renderSettings)
                                     ? SdfPath(opt.renderSettings)
                                     : SdfPath();
            const UsdRenderSettings prim(path.IsAbsolutePath() ? stage->GetPrimAtPath(path)
                                                               : UsdPrim());
            if (!prim) return "no UsdRenderSettings prim at '" + opt.renderSettings + "'";
            spec = UsdRenderComputeSpec(prim, {TfToken("dermis")});
            if (spec.products.empty())
                return "render settings '" + opt.renderSettings + "' have no products";
            // The prim's dermis: attributes, then the command line's settings over them.
            for (const auto& [k, v] : spec.namespacedSettings)
                settings[TfToken(k)] = v;
        }
        for (const auto& [k, v] : opt.settings)
            settings[TfToken(k)] = settingValue(v);
        settings[HdRenderSettingsTokens->enableInteractive] = VtValue(false);
        delegate =
            HdRendererPluginRegistry::GetInstance().CreateRenderDelegate(TfToken(id), settings);
        if (!delegate) return "renderer '" + opt.renderer + "' could not create a render delegate";
        // The settings map given at creation is not applied by every
        // delegate (hdEmbree ignores it): set each one as well.
        for (const auto& [k, v] : settings)
            delegate->SetRenderSetting(k, v);
        index.reset(HdRenderIndex::New(delegate.Get(), HdDriverVector()));
        if (!index) return "cannot create a render index";
        if (opt.sceneIndex) {
            UsdImagingCreateSceneIndicesInfo info;
            info.stage = stage;
            sceneIndices = UsdImagingCreateSceneIndices(info);
            HdSceneIndexBaseRefPtr last = sceneIndices.finalSceneIndex;
            // As usdview does: the stage's renderSettingsPrimPath is the active render settings
            // prim, whose settings a delegate may take (Dermis takes its dermis: attributes).
            std::string active = opt.productsByDelegate ? opt.renderSettings : "";
            if (active.empty() &&
                stage->HasAuthoredMetadata(UsdRenderTokens->renderSettingsPrimPath))
                stage->GetMetadata(UsdRenderTokens->renderSettingsPrimPath, &active);
            if (!active.empty() && SdfPath::IsValidPathString(active)) {
                auto globals = HdsiSceneGlobalsSceneIndex::New(last);
                globals->SetActiveRenderSettingsPrimPath(SdfPath(active));
                last = globals;
            }
            auto ds = HdsiLegacyDisplayStyleOverrideSceneIndex::New(last);
            ds->SetRefineLevel({true, opt.refine});
            terminal = ds;
            index->InsertSceneIndex(terminal, SdfPath::AbsoluteRootPath());
            sceneIndices.stageSceneIndex->SetTime(UsdTimeCode::Default());
        } else {
            sceneDelegate =
                std::make_unique<UsdImagingDelegate>(index.get(), SdfPath::AbsoluteRootPath());
            sceneDelegate->Populate(stage->GetPseudoRoot());
            sceneDelegate->SetRefineLevelFallback(opt.refine);
            sceneDelegate->SetTime(UsdTimeCode::Default());
        }
        const TfToken repr = opt.refine > 0 ? HdReprTokens->refined : HdReprTokens->smoothHull;
        task = std::make_shared<RenderTask>(index.get(), SdfPath("/dermis_hdrender/task"), repr);
        // The delegate's products frame themselves: no camera, framing or AOV of the host's.
        return opt.productsByDelegate ? std::string() : setUpCamera();
    }

    std::string setUpCamera() {
        UsdGeomCamera cam;
        if (opt.camera == "none") {
            // framed automatically, whatever cameras the stage has
        } else if (!opt.camera.empty()) {
            const SdfPath path =
                SdfPath::IsValidPathString(opt.camera) ? SdfPath(opt.camera) : SdfPath();
            cam =
                path.IsAbsolutePath() ? UsdGeomCamera(stage->GetPrimAtPath(path)) : UsdGeomCamera();
            if (!cam) return "no camera at '" + opt.camera + "'";
        } else {
            for (const UsdPrim& p : stage->Traverse())
                if (p.IsA<UsdGeomCamera>()) {
                    cam = UsdGeomCamera(p);
                    break;
                }
        }
        double aspect = 1;
        if (cam) {
            float h = 0, v = 0;
            cam.GetHorizontalApertureAttr().Get(&h);
            cam.GetVerticalApertureAttr().Get(&v);
            if (h > 0 && v > 0) aspect = double(h) / v;
            task->camera = cam.GetPath();
        }
        if (opt.height <= 0) opt.height = std::max(1, int(std::lround(opt.width / aspect)));
        if (const std::string err = dermis::frameWindow(opt.tile, opt.crop, opt.width, opt.height,
                                                        &window, &tileIndex, &tileCount);
            !err.empty())
            return err;
        if (opt.tiled() && !cam)
            return "--tile and --crop need a camera prim (the stage has none, or --camera names "
                   "none)";
        // The display window is the frame, the data window what this process renders: a
        // delegate that honours the data window (Dermis does) renders a tile's pixels as the
        // whole frame's.
        if (!opt.productWindow.empty()) window = opt.productWindow;
        task->state->SetFraming(CameraUtilFraming(
            GfRange2f(GfVec2f(0), GfVec2f(float(opt.width), float(opt.height))),
            GfRect2i(GfVec2i(window.x0, window.y0), window.width(), window.height()),
            opt.pixelAspect));
        task->state->SetOverrideWindowPolicy(opt.windowPolicy);
        if (!cam) {
            task->state->freeCamera = true;
            frameStage(stage, double(opt.width) / opt.height, &task->state->view,
                       &task->state->proj);
        }
        // Again for each render product: the last product's buffers go first.
        for (HdRenderBuffer* b : buffers)
            delegate->DestroyBprim(b);
        buffers.clear();
        HdRenderPassAovBindingVector bindings;
        for (size_t i = 0; i < opt.aovs.size(); ++i) {
            const std::string& name = opt.aovs[i];
            const TfToken aov(name);
            const SdfPath bufferId("/dermis_hdrender/aov_" + std::to_string(i));
            const HdAovDescriptor desc = delegate->GetDefaultAovDescriptor(aov);
            if (desc.format == HdFormatInvalid)
                return "renderer '" + opt.renderer + "' has no AOV '" + name + "'";
            auto* rb = static_cast<HdRenderBuffer*>(
                delegate->CreateBprim(HdPrimTypeTokens->renderBuffer, bufferId));
            if (!rb ||
                !rb->Allocate(GfVec3i(opt.width, opt.height, 1), desc.format, desc.multiSampled))
                return "cannot allocate the '" + name + "' render buffer";
            buffers.push_back(rb);
            HdRenderPassAovBinding b;
            b.aovName = aov;
            b.renderBuffer = rb;
            b.renderBufferId = bufferId;
            b.clearValue = desc.clearValue;
            b.aovSettings = desc.aovSettings;
            bindings.push_back(b);
        }
        task->state->SetAovBindings(bindings);
        return {};
    }

    // Executes until converged; returns false on timeout.
    bool render(double* firstImage, double* total) {
        const auto t0 = std::chrono::steady_clock::now();
        auto since = [&] {
            return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        };
        *firstImage = -1;
        HdTaskSharedPtrVector tasks{task};
        // Polled every millisecond until the first image (its time is the figure that compares
        // delegates), then less and less often.
        for (int wait = 1;; wait = *firstImage < 0 ? 1 : std::min(wait * 2, 50)) {
            engine.Execute(index.get(), &tasks);
            if (*firstImage < 0) {
                // A pass of samples done, or Dermis's preview before it: the first image a host
                // shows.
                const VtDictionary stats = delegate->GetRenderStats();
                auto positive = [&](const std::string& key) {
                    auto it = stats.find(key);
                    return it != stats.end() &&
                           VtValue::Cast<double>(it->second).GetWithDefault<double>(0) > 0;
                };
                if (positive(HdPerfTokens->numCompletedSamples.GetString()) ||
                    positive("dermis:firstImageSeconds"))
                    *firstImage = since();
            }
            if (task->IsConverged()) break;
            if (since() > opt.timeout) return false;
            std::this_thread::sleep_for(std::chrono::milliseconds(wait));
        }
        *total = since();
        if (*firstImage < 0) *firstImage = *total;
        return true;
    }

    // Dermis's account of how the scene (or its last edit) was built, when the delegate gives one.
    void printWorldStats(const std::string& label) const {
        const VtDictionary stats = delegate->GetRenderStats();
        if (opt.printStats)
            for (const auto& [name, value] : stats)
                std::printf("%s: stat %s = %s\n", label.c_str(), name.c_str(),
                            TfStringify(value).c_str());
        auto get = [&](const char* key) -> VtValue {
            auto it = stats.find(key);
            return it == stats.end() ? VtValue() : it->second;
        };
        const VtValue built = get("dermis:meshesBuilt");
        if (built.IsEmpty()) return;
        auto count = [&](const char* key) {
            return VtValue::Cast<int>(get(key)).GetWithDefault(0);
        };
        auto real = [&](const char* key) {
            return VtValue::Cast<double>(get(key)).GetWithDefault(0.0);
        };
        auto count64 = [&](const char* key) {
            return (long long)VtValue::Cast<int64_t>(get(key)).GetWithDefault(int64_t(0));
        };
        std::printf("%s: meshes %d built, %d refitted, %d reused (refine %.4f s, BVH %.4f s); "
                    "packed textures %.1f MB, %d released; %lld NaN/Inf samples dropped, %lld "
                    "negative clamped\n",
                    label.c_str(), count("dermis:meshesBuilt"), count("dermis:meshesRefit"),
                    count("dermis:meshesReused"), real("dermis:refineSeconds"),
                    real("dermis:bvhSeconds"), real("dermis:textureMegabytes"),
                    count("dermis:texturesReleased"), count64("dermis:droppedSamples"),
                    count64("dermis:negativeSamples"));
        const int block = count("dermis:firstImageBlock");
        const std::string firstPass = block > 1 ? "preview (a path per " + std::to_string(block) +
                                                      "x" + std::to_string(block) + " pixels)"
                                                : std::string("first pass");
        std::printf("%s: first image %.3f s in the delegate: sync %.3f s, scene %.3f s, World "
                    "%.3f s (textures %.3f s), set-up %.3f s, %s %.3f s; peak memory %.0f MB\n",
                    label.c_str(), real("dermis:firstImageSeconds"), real("dermis:syncSeconds"),
                    real("dermis:sceneSeconds"), real("dermis:worldSeconds"),
                    real("dermis:textureSeconds"), real("dermis:setupSeconds"), firstPass.c_str(),
                    real("dermis:firstPassSeconds"), double(count64("peakMemory")) / 1e6);
        const VtValue perMaterial = get("dermis:normalSetMegabytes");
        if (perMaterial.IsHolding<VtDictionary>())
            for (const auto& [material, mb] : perMaterial.UncheckedGet<VtDictionary>())
                std::printf("%s: material '%s': normal set %.1f MB in memory\n", label.c_str(),
                            material.c_str(), VtValue::Cast<double>(mb).GetWithDefault(0.0));
    }

    // Renders and writes every AOV (first to `out`). Returns "" or an error.
    std::string renderAndWrite(const std::string& out, const std::string& label,
                               dermis::Image* first) {
        double ttfi = 0, total = 0;
        if (!render(&ttfi, &total))
            return "render did not converge within " + std::to_string(opt.timeout) + " s";
        std::printf("%s: time to first image %.3f s, total %.3f s (%s, %dx%d)\n", label.c_str(),
                    ttfi, total, opt.renderer.c_str(), opt.width, opt.height);
        printWorldStats(label);
        for (size_t i = 0; i < buffers.size(); ++i) {
            const dermis::Image img = HdDermisReadBuffer(buffers[i]);
            const std::string path = i == 0 ? out : withSuffix(out, opt.aovs[i]);
            const std::string err = HdDermisWriteAov(img, opt.aovs[i], path);
            if (!err.empty()) return err;
            std::printf("wrote %s (%s)\n", path.c_str(), opt.aovs[i].c_str());
            if (i == 0) *first = img;
        }
        return {};
    }

    // --settings: renders each raster product of the render settings with its camera, size,
    // pixel aspect, data window and vars, and writes it to its productName: an EXR with a layer
    // per var (the colour var's channels are R, G, B, A, the others VAR.R... or VAR), or a PNG of
    // its first var. Vars the renderer has no AOV for are skipped with a warning. Returns "" or
    // an error.
    std::string renderProducts() {
        int written = 0;
        for (const UsdRenderSpec::Product& product : spec.products) {
            const std::string where = "render product '" + product.renderProductPath.GetString();
            if (product.type != UsdRenderTokens->raster) {
                std::fprintf(stderr, "dermis-hdrender: %s': type '%s' is not raster; skipped\n",
                             where.c_str(), product.type.GetText());
                continue;
            }
            const std::string file = product.name.GetString();
            if (file.empty()) return where + "' has no productName";
            std::vector<std::string> aovs, vars;
            for (size_t v : product.renderVarIndices) {
                const UsdRenderSpec::RenderVar& var = spec.renderVars[v];
                const std::string aov = HdDermisRenderVarAov(var.sourceName, var.sourceType);
                const bool lpe = aov.empty();
                if (lpe ||
                    delegate->GetDefaultAovDescriptor(TfToken(aov)).format == HdFormatInvalid) {
                    std::fprintf(stderr,
                                 "dermis-hdrender: render var '%s': renderer '%s' has no AOV "
                                 "'%s'%s; skipped\n",
                                 var.renderVarPath.GetText(), opt.renderer.c_str(), aov.c_str(),
                                 lpe ? " (light path expressions are not supported)" : "");
                    continue;
                }
                aovs.push_back(aov);
                vars.push_back(var.renderVarPath.GetName());
            }
            if (aovs.empty()) {
                std::fprintf(stderr, "dermis-hdrender: %s': no render var to render; skipped\n",
                             where.c_str());
                continue;
            }
            const GfVec2i size = product.resolution;
            if (size[0] < 1 || size[1] < 1 || size[0] > 16384 || size[1] > 16384)
                return where + "': resolution " + std::to_string(size[0]) + "x" +
                       std::to_string(size[1]) + " is not within 1..16384";
            opt.aovs = aovs;
            opt.camera = product.cameraPath.GetString();
            opt.width = size[0];
            opt.height = size[1];
            opt.pixelAspect = dermis::hydra::productPixelAspect(product.pixelAspectRatio);
            opt.windowPolicy = HdDermisConformPolicy(product.aspectRatioConformPolicy);
            opt.productWindow = HdDermisProductPixels(product.dataWindowNDC, size[0], size[1]);
            if (opt.productWindow.empty()) return where + "': its data window holds no pixel";
            for (const auto& [k, v] : product.namespacedSettings)
                delegate->SetRenderSetting(TfToken(k), v);
            if (const std::string e = setUpCamera(); !e.empty()) return where + "': " + e;
            double ttfi = 0, total = 0;
            if (!render(&ttfi, &total))
                return "render did not converge within " + std::to_string(opt.timeout) + " s";
            std::printf("%s': time to first image %.3f s, total %.3f s (%s, %dx%d)\n",
                        where.c_str(), ttfi, total, opt.renderer.c_str(), opt.width, opt.height);
            if (const std::string e = writeProduct(file, vars); !e.empty()) return e;
            ++written;
        }
        if (written == 0) return "no render product was rendered";
        return {};
    }

    // --products-by-delegate: executes the pass, which binds no AOVs, until the delegate has
    // written every product; then each raster product's file must be there.
    std::string productsByDelegate() {
        // A file already there counts only if the render changed it.
        std::map<std::string, fs::file_time_type> before;
        for (const UsdRenderSpec::Product& product : spec.products)
            if (std::error_code e; fs::exists(product.name.GetString(), e))
                before[product.name.GetString()] = fs::last_write_time(product.name.GetString(), e);
        double ttfi = 0, total = 0;
        if (!render(&ttfi, &total))
            return "render did not converge within " + std::to_string(opt.timeout) + " s";
        int written = 0;
        for (const UsdRenderSpec::Product& product : spec.products) {
            if (product.type != UsdRenderTokens->raster) continue;
            const std::string file = product.name.GetString();
            std::error_code e;
            const bool there =
                fs::exists(file, e) &&
                (!before.count(file) || fs::last_write_time(file, e) != before[file]);
            written += there;
            std::printf("render product '%s': %s %s\n", product.renderProductPath.GetText(),
                        product.name.GetText(), there ? "written by the delegate" : "not written");
        }
        std::printf("products by the delegate: %d written, total %.3f s (%s)\n", written, total,
                    opt.renderer.c_str());
        if (written == 0) return "the delegate wrote no render product";
        return {};
    }

    // The buffers of a product's vars to `file` (see renderProducts), its data window's pixels.
    std::string writeProduct(const std::string& file, const std::vector<std::string>& vars) {
        std::vector<HdDermisProductLayer> layers;
        std::string listed;
        for (size_t i = 0; i < vars.size(); ++i) {
            layers.push_back({vars[i], opt.aovs[i], HdDermisReadBuffer(buffers[i])});
            listed += (i ? ", " : "") + vars[i] + " (" + opt.aovs[i] + ")";
        }
        if (const std::string e = HdDermisWriteProduct(file, layers, window); !e.empty()) return e;
        std::printf("wrote %s (%s)\n", file.c_str(),
                    fs::path(file).extension() == ".exr" ? listed.c_str() : vars[0].c_str());
        return {};
    }

    void setTime(UsdTimeCode time) {
        if (sceneDelegate)
            sceneDelegate->SetTime(time);
        else
            sceneIndices.stageSceneIndex->SetTime(time);
    }

    // Renders the window and writes every AOV's pixels in it to one tile file (dermis merge
    // assembles the frame). Returns "" or an error.
    std::string renderTile(const std::string& out, const std::string& label,
                           std::optional<int> frame) {
        double ttfi = 0, total = 0;
        if (!render(&ttfi, &total))
            return "render did not converge within " + std::to_string(opt.timeout) + " s";
        std::printf("%s: tile %s of %dx%d, time to first image %.3f s, total %.3f s (%s)\n",
                    label.c_str(), opt.tile.empty() ? "(crop)" : opt.tile.c_str(), opt.width,
                    opt.height, ttfi, total, opt.renderer.c_str());
        printWorldStats(label);
        dermis::TileHeader tile;
        tile.imageWidth = opt.width;
        tile.imageHeight = opt.height;
        tile.window = window;
        tile.tileIndex = tileIndex;
        tile.tileCount = tileCount;
        tile.fromHydra = true;
        // What makes tiles one frame: every option and setting that changes a pixel (not the
        // thread count).
        std::map<std::string, std::string> settings(opt.settings.begin(), opt.settings.end());
        settings.erase("dermis:threads");
        tile.jobText = "stage=" + fs::path(opt.stage).filename().string() +
                       "\nrenderer=" + opt.renderer + "\nsize=" + std::to_string(opt.width) + "x" +
                       std::to_string(opt.height) + "\ncamera=" + task->camera.GetString() +
                       "\nrefine=" + std::to_string(opt.refine) +
                       "\nsceneIndex=" + (opt.sceneIndex ? "yes" : "no") +
                       "\ntime=" + (frame ? std::to_string(*frame) : "default") + "\n";
        for (const auto& [k, v] : settings)
            tile.jobText += k + "=" + v + "\n";
        const auto spp =
            settings.find(HdRenderSettingsTokens->convergedSamplesPerPixel.GetString());
        tile.samplesPerPixel = spp == settings.end() ? 0 : std::atoi(spp->second.c_str());
        const auto seed = settings.find("dermis:seed");
        tile.seed = seed == settings.end() ? 0 : std::strtoull(seed->second.c_str(), nullptr, 10);
        std::string err;
        tile.jobKey = dermis::jobKey({opt.stage}, tile.jobText, &err);
        if (tile.jobKey.empty()) return err;
        std::vector<dermis::Image> images;
        for (size_t i = 0; i < buffers.size(); ++i) {
            dermis::Aov aov;
            HdDermisEngineAov(opt.aovs[i], &aov); // checked in main
            tile.aovs.push_back(aov);
            const dermis::Image all = HdDermisReadBuffer(buffers[i]);
            dermis::Image part(window.width(), window.height(), all.channels);
            for (int y = 0; y < part.height; ++y)
                std::copy_n(all.at(window.x0, window.y0 + y), size_t(part.width) * all.channels,
                            part.at(0, y));
            tile.channels.push_back(all.channels);
            images.push_back(std::move(part));
        }
        if (err = dermis::writeTile(images, tile, out); !err.empty()) return err;
        std::printf("wrote tile %s\n", out.c_str());
        return {};
    }

    // Applies the edit layer as the strongest opinion. When it only sets
    // values of existing attributes (the common "delta"), they are authored
    // through Usd into an anonymous layer inserted before population, so
    // only the prims concerned are dirtied and change tracking itself is
    // tested; anything else (new prims, arcs, time samples) is inserted as a
    // sublayer, which resyncs the stage.
    std::string applyEdit() {
        SdfLayerRefPtr layer = SdfLayer::FindOrOpen(opt.edit);
        if (!layer) return "cannot open edit layer '" + opt.edit + "'";
        std::vector<std::pair<UsdAttribute, VtValue>> values;
        bool replayable = layer->GetSubLayerPaths().empty();
        layer->Traverse(SdfPath::AbsoluteRootPath(), [&](const SdfPath& path) {
            if (!replayable || path == SdfPath::AbsoluteRootPath()) return;
            const SdfSpecHandle spec = layer->GetObjectAtPath(path);
            if (path.IsPrimPath()) {
                const SdfPrimSpecHandle prim = layer->GetPrimAtPath(path);
                for (const TfToken& key : prim->ListInfoKeys())
                    if (key != SdfFieldKeys->Specifier) replayable = false;
                replayable = replayable && prim->GetSpecifier() == SdfSpecifierOver;
            } else if (path.IsPrimPropertyPath()) {
                const SdfAttributeSpecHandle attr = layer->GetAttributeAtPath(path);
                UsdAttribute target = stage->GetAttributeAtPath(path);
                if (!attr || !target || !attr->HasDefaultValue() ||
                    attr->HasInfo(SdfFieldKeys->TimeSamples))
                    replayable = false;
                else
                    values.emplace_back(target, attr->GetDefaultValue());
            } else {
                replayable = false;
            }
        });
        if (replayable) {
            UsdEditContext context(stage, edits);
            for (auto& [attr, value] : values)
                attr.Set(value);
            std::printf("edit: %zu attribute value(s) from %s\n", values.size(), opt.edit.c_str());
        } else {
            stage->GetSessionLayer()->InsertSubLayerPath(layer->GetIdentifier(), 0);
            std::printf("edit: %s inserted as a sublayer\n", opt.edit.c_str());
        }
        applyPendingUpdates();
        return {};
    }

    void applyPendingUpdates() {
        if (sceneDelegate)
            sceneDelegate->ApplyPendingUpdates();
        else
            sceneIndices.stageSceneIndex->ApplyPendingUpdates();
    }

    // Random edits, Pause, Resume, Stop and render steps while the render runs (a fixed
    // sequence for a given count). Returns "" or an error.
    std::string stress(int cycles) {
        std::vector<UsdPrim> movable;
        for (const UsdPrim& p : stage->Traverse())
            if (p.IsA<UsdGeomGprim>()) movable.push_back(p);
        if (movable.empty()) return "--stress: the stage has no gprim to edit";
        std::mt19937 rng(12345);
        HdTaskSharedPtrVector tasks{task};
        int counts[7] = {0, 0, 0, 0, 0, 0, 0};
        for (int i = 0; i < cycles; ++i) {
            const int action = int(rng() % 7);
            ++counts[action];
            UsdPrim prim = movable[rng() % movable.size()];
            switch (action) {
            case 0: { // move: a translate op of its own in the edit layer
                UsdEditContext context(stage, edits);
                const double dx = double(rng() % 1000) / 1000.0 - 0.5;
                UsdGeomXformable x(prim);
                UsdAttribute t = prim.GetAttribute(TfToken("xformOp:translate:dermisStress"));
                if (!t) {
                    x.AddTranslateOp(UsdGeomXformOp::PrecisionDouble, TfToken("dermisStress"))
                        .Set(GfVec3d(dx * 0.1, 0, 0));
                } else {
                    GfVec3d v;
                    t.Get(&v);
                    t.Set(GfVec3d(v[0] + dx * 0.1, v[1], v[2]));
                }
                applyPendingUpdates();
                break;
            }
            case 1: { // hide or show
                UsdEditContext context(stage, edits);
                UsdGeomImageable im(prim);
                TfToken vis;
                im.GetVisibilityAttr().Get(&vis);
                im.GetVisibilityAttr().Set(vis == UsdGeomTokens->invisible
                                               ? UsdGeomTokens->inherited
                                               : UsdGeomTokens->invisible);
                applyPendingUpdates();
                break;
            }
            case 2:
                delegate->Pause();
                break;
            case 3:
                delegate->Resume();
                break;
            case 4:
                delegate->Stop(rng() % 2 == 0);
                break;
            case 5: // Hydra's way out of Stop
                delegate->Restart();
                break;
            default:
                engine.Execute(index.get(), &tasks);
                break;
            }
            if (rng() % 4 == 0) engine.Execute(index.get(), &tasks);
        }
        // Running again, as a host would leave it: Restart after a Stop, Resume after a Pause.
        delegate->Restart();
        delegate->Resume();
        std::printf("stress: %d cycles (%d moves, %d visibility edits, %d pauses, %d resumes, "
                    "%d stops, %d restarts, %d render steps)\n",
                    cycles, counts[0], counts[1], counts[2], counts[3], counts[4], counts[5],
                    counts[6]);
        return {};
    }
};

} // namespace

int main(int argc, char** argv) {
    // OpenUSD frees stages and layers on a detached TBB task by default; a task still running
    // when the process exits meets TBB's torn-down state and aborts ("pure virtual method
    // called"), so a finished batch render could exit 134. Freeing synchronously costs a
    // little at teardown and ends that race. A value the user set is kept.
    setenv("WORK_SYNCHRONIZE_ASYNC_DESTROY_CALLS", "1", 0);
    Harness h;
    if (const int status = parseArgs(argc, argv, &h.opt); status >= 0) return status;
    if (h.opt.tiled()) {
        if (fs::path(h.opt.out).extension() != ".exr")
            return fail("--tile and --crop write a tile file: -o must end in .exr (got '" +
                        h.opt.out + "'); `dermis merge` makes the images");
        for (const std::string& a : h.opt.aovs) {
            dermis::Aov aov;
            if (!HdDermisEngineAov(a, &aov))
                return fail("--tile: AOV '" + a + "' is not one a tile holds (" +
                            dermis::aovNameList() + ")");
        }
    }
    if (!h.opt.renderSettings.empty()) {
        if (h.opt.tiled() || !h.opt.frames.empty() || !h.opt.edit.empty() ||
            !h.opt.compare.empty() || h.opt.stress > 0)
            return fail("--settings renders the products as they are: not with --tile, --crop, "
                        "--frames, --edit, --compare or --stress");
    } else if (h.opt.out.empty()) {
        return fail("-o OUT is required (or --settings, whose products name their files)");
    }
    h.opt.sceneIndex |= h.opt.productsByDelegate; // the active settings prim is a scene index's
    if (const std::string e = h.setUp(); !e.empty()) return fail(e);
    if (h.opt.productsByDelegate) {
        if (const std::string e = h.productsByDelegate(); !e.empty()) return fail(e);
        return 0;
    }
    if (!h.opt.renderSettings.empty()) {
        if (const std::string e = h.renderProducts(); !e.empty()) return fail(e);
        return 0;
    }
    if (h.opt.stress > 0) {
        // After the cycles, the render must be the one a fresh pipeline makes of the final
        // stage: any edit lost on the way (or a render stuck paused) shows as a difference.
        if (const std::string e = h.stress(h.opt.stress); !e.empty()) return fail(e);
        dermis::Image stressed, fresh;
        if (const std::string e = h.renderAndWrite(h.opt.out, "after stress", &stressed);
            !e.empty())
            return fail(e);
        const std::string flat = withSuffix(h.opt.out, "final", ".usda");
        if (!h.stage->Export(flat)) return fail("cannot write " + flat);
        Harness check;
        check.opt = h.opt;
        check.opt.stage = flat;
        check.opt.stress = 0;
        if (const std::string e = check.setUp(); !e.empty()) return fail(e);
        if (const std::string e =
                check.renderAndWrite(withSuffix(h.opt.out, "fresh"), "fresh render", &fresh);
            !e.empty())
            return fail(e);
        const double e = dermis::rmse(stressed, fresh);
        std::printf("stress: RMSE %.6g between the stressed and the fresh render: %s\n", e,
                    e <= 1e-6 ? "same" : "DIFFERENT (an edit was lost)");
        return e <= 1e-6 ? 0 : 1;
    }
    dermis::Image first;
    if (h.opt.tiled() || !h.opt.frames.empty()) {
        // Frames (time codes) and tiles: the farm's tasks (dermis farm submit STAGE).
        if (!h.opt.compare.empty() || !h.opt.edit.empty())
            return fail("--compare and --edit render one whole frame: not with --frames or "
                        "--tile");
        if (h.opt.frames.size() > 1 && h.opt.out.find('#') == std::string::npos)
            return fail("several frames need a frame number in -o, as #### (got '" + h.opt.out +
                        "')");
        std::vector<std::optional<int>> frames(h.opt.frames.begin(), h.opt.frames.end());
        if (frames.empty()) frames.push_back(std::nullopt);
        for (const std::optional<int>& f : frames) {
            h.setTime(f ? UsdTimeCode(*f) : UsdTimeCode::Default());
            const std::string out = f ? dermis::framePath(h.opt.out, *f) : h.opt.out;
            const std::string label = f ? "frame " + std::to_string(*f) : "render";
            if (const std::string e = h.opt.tiled() ? h.renderTile(out, label, f)
                                                    : h.renderAndWrite(out, label, &first);
                !e.empty())
                return fail(e);
        }
        return 0;
    }
    if (const std::string e = h.renderAndWrite(h.opt.out, "render", &first); !e.empty())
        return fail(e);
    int rc = 0;
    if (!h.opt.compare.empty()) {
        dermis::Image ref;
        const dermis::ImageReadResult r = dermis::readImage(h.opt.compare, ref);
        if (!r.ok) return fail(r.error);
        if (ref.width != first.width || ref.height != first.height) {
            std::printf("compare: %s is %dx%d, the render %dx%d\n", h.opt.compare.c_str(),
                        ref.width, ref.height, first.width, first.height);
            rc = 1;
        } else {
            dermis::Image diff;
            const double e = dermis::rmse(first, ref, &diff);
            const bool ok = e <= h.opt.tolerance;
            std::printf("compare: RMSE %.6g against %s (tolerance %.6g): %s\n", e,
                        h.opt.compare.c_str(), h.opt.tolerance, ok ? "ok" : "DIFFERENT");
            if (!ok) {
                const std::string path = withSuffix(h.opt.out, "diff", ".exr");
                if (const std::string we = dermis::writeImageAtomic(path, diff, 32); !we.empty())
                    return fail(we);
                std::printf("wrote %s\n", path.c_str());
                rc = 1;
            }
        }
    }
    if (!h.opt.edit.empty()) {
        if (const std::string e = h.applyEdit(); !e.empty()) return fail(e);
        if (const std::string e =
                h.renderAndWrite(withSuffix(h.opt.out, "edited"), "edited", &first);
            !e.empty())
            return fail(e);
    }
    return rc;
}
