#include "renderDelegate.h"

#include "instancer.h"
#include "light.h"
#include "material.h"
#include "mesh.h"
#include "renderBuffer.h"
#include "renderPass.h"
#include "renderSettings.h"

#include "core/log.h"
#include "core/memory.h"
#include "shading/bsdf.h"

#include "pxr/base/tf/diagnostic.h"
#include "pxr/base/tf/getenv.h"
#include "pxr/imaging/hd/camera.h"
#include "pxr/imaging/hd/extComputation.h"
#include "pxr/imaging/hd/perfLog.h"
#include "pxr/imaging/hd/tokens.h"

#include <mutex>
#include <optional>

PXR_NAMESPACE_OPEN_SCOPE

TF_DEFINE_PUBLIC_TOKENS(HdDermisRenderSettingsTokens, HDDERMIS_RENDER_SETTINGS_TOKENS);

namespace {

// Implicit surfaces are their own Rprims on the scene-index path (sceneIndexPlugins.cpp).
const TfTokenVector kRprimTypes = {HdPrimTypeTokens->mesh, HdPrimTypeTokens->sphere,
                                   HdPrimTypeTokens->cylinder, HdPrimTypeTokens->cone,
                                   HdPrimTypeTokens->capsule};
const TfTokenVector kSprimTypes = {
    HdPrimTypeTokens->camera,         HdPrimTypeTokens->material,
    HdPrimTypeTokens->extComputation, HdPrimTypeTokens->distantLight,
    HdPrimTypeTokens->sphereLight,    HdPrimTypeTokens->rectLight,
    HdPrimTypeTokens->diskLight,      HdPrimTypeTokens->cylinderLight,
    HdPrimTypeTokens->domeLight};
const TfTokenVector kBprimTypes = {HdPrimTypeTokens->renderBuffer,
                                   HdPrimTypeTokens->renderSettings};

const TfToken kAlbedoAov("albedo");

// Engine messages: warnings and errors to Tf, information only on request
// (HDDERMIS_VERBOSE=1) so that usdview's console stays quiet.
void _InstallLogSink() {
    static std::once_flag once;
    std::call_once(once, [] {
        const bool verbose = TfGetenvBool("HDDERMIS_VERBOSE", false);
        dermis::setLogSink([verbose](dermis::LogLevel level, const std::string& msg) {
            switch (level) {
            case dermis::LogLevel::Error:
                TF_RUNTIME_ERROR("Dermis: %s", msg.c_str());
                break;
            case dermis::LogLevel::Warning:
                TF_WARN("Dermis: %s", msg.c_str());
                break;
            default:
                if (verbose) TF_STATUS("Dermis: %s", msg.c_str());
                break;
            }
        });
    });
}

// One resource registry for every delegate, as hdEmbree does.
HdResourceRegistrySharedPtr _SharedResourceRegistry() {
    static std::mutex mutex;
    static std::weak_ptr<HdResourceRegistry> shared;
    std::lock_guard<std::mutex> lock(mutex);
    HdResourceRegistrySharedPtr r = shared.lock();
    if (!r) {
        r = std::make_shared<HdResourceRegistry>();
        shared = r;
    }
    return r;
}

std::optional<dermis::LightType> _LightType(const TfToken& t) {
    if (t == HdPrimTypeTokens->domeLight) return dermis::LightType::Dome;
    if (t == HdPrimTypeTokens->distantLight) return dermis::LightType::Distant;
    if (t == HdPrimTypeTokens->sphereLight) return dermis::LightType::Sphere;
    if (t == HdPrimTypeTokens->rectLight) return dermis::LightType::Rect;
    if (t == HdPrimTypeTokens->diskLight) return dermis::LightType::Disk;
    if (t == HdPrimTypeTokens->cylinderLight) return dermis::LightType::Cylinder;
    return std::nullopt;
}

} // namespace

HdDermisRenderDelegate::HdDermisRenderDelegate() : HdRenderDelegate() {
    _Initialize();
}

HdDermisRenderDelegate::HdDermisRenderDelegate(HdRenderSettingsMap const& settings)
    : HdRenderDelegate(settings) {
    _Initialize();
}

void HdDermisRenderDelegate::_Initialize() {
    _InstallLogSink();
    _resourceRegistry = _SharedResourceRegistry();
    // Every scene has preview surfaces (at least the fallback material); a render that needs
    // the table first waits for it (it is built once, under a once flag).
    _tables = std::async(std::launch::async, [] {
        dermis::microfacet::prepareAlbedoTable(dermis::SpecularModel::GGX);
    });
    // Every setting Dermis reads: its label in hosts' dialogs, its key, its default (the
    // engine's own where it has one). ReadSettings falls back on these defaults: they are
    // written here only.
    const dermis::RenderSettings d;
    _settingDescriptors = {
        {"Samples per pixel", HdRenderSettingsTokens->convergedSamplesPerPixel, VtValue(64)},
        {"Samples per pixel (Dermis)", HdDermisRenderSettingsTokens->spp, VtValue(64)},
        {"Maximum path depth", HdDermisRenderSettingsTokens->maxDepth, VtValue(d.maxDepth)},
        {"Shading mode (material: each material's own; or for every material: " +
             dermis::shadingModeNameList() + ")",
         HdDermisRenderSettingsTokens->shadingMode, VtValue(std::string("material"))},
        {"Normal map in normal-map mode (" + dermis::normalMapChoiceNameList() + ")",
         HdDermisRenderSettingsTokens->normalMapChoice,
         VtValue(std::string(dermis::normalMapChoiceName(d.shading.normalMapChoice)))},
        {"Random seed", HdDermisRenderSettingsTokens->seed, VtValue(int(d.seed))},
        {"Threads (0 = all cores)", HdDermisRenderSettingsTokens->threads, VtValue(d.threads)},
        {"Dome light visible to camera", HdRenderSettingsTokens->domeLightCameraVisibility,
         VtValue(true)},
        {"Scene units in metres (the stage's metersPerUnit)",
         HdDermisRenderSettingsTokens->metersPerUnit,
         VtValue(double(0.001 / dermis::kUsdDefaultUnitsPerMm))},
    };
    // dermis:spp and convergedSamplesPerPixel are one setting: a value given
    // for either at construction sets both.
    for (const TfToken& k :
         {HdDermisRenderSettingsTokens->spp, HdRenderSettingsTokens->convergedSamplesPerPixel}) {
        auto it = _settingsMap.find(k);
        if (it != _settingsMap.end()) {
            const VtValue v = it->second;
            _settingsMap[HdDermisRenderSettingsTokens->spp] = v;
            _settingsMap[HdRenderSettingsTokens->convergedSamplesPerPixel] = v;
        }
    }
    _PopulateDefaultSettings(_settingDescriptors);

    _param = std::make_unique<HdDermisRenderParam>(&_renderThread);
    _renderer = std::make_unique<HdDermisRenderer>(_param.get());
    _renderThread.SetRenderCallback([this] { _renderer->Render(&_renderThread); });
    _renderThread.StartThread();
}

HdDermisRenderDelegate::~HdDermisRenderDelegate() {
    _param->StopRender();
    _renderThread.StopThread();
}

const TfTokenVector& HdDermisRenderDelegate::GetSupportedRprimTypes() const {
    return kRprimTypes;
}
const TfTokenVector& HdDermisRenderDelegate::GetSupportedSprimTypes() const {
    return kSprimTypes;
}
const TfTokenVector& HdDermisRenderDelegate::GetSupportedBprimTypes() const {
    return kBprimTypes;
}

HdResourceRegistrySharedPtr HdDermisRenderDelegate::GetResourceRegistry() const {
    return _resourceRegistry;
}

void HdDermisRenderDelegate::SetRenderSetting(TfToken const& key, VtValue const& value) {
    if (key == HdDermisRenderSettingsTokens->spp ||
        key == HdRenderSettingsTokens->convergedSamplesPerPixel) {
        HdRenderDelegate::SetRenderSetting(HdDermisRenderSettingsTokens->spp, value);
        HdRenderDelegate::SetRenderSetting(HdRenderSettingsTokens->convergedSamplesPerPixel, value);
        return;
    }
    HdRenderDelegate::SetRenderSetting(key, value);
}

TfTokenVector HdDermisRenderDelegate::GetRenderSettingsNamespaces() const {
    return {TfToken("dermis")};
}

HdRenderSettingDescriptorList HdDermisRenderDelegate::GetRenderSettingDescriptors() const {
    return _settingDescriptors;
}

template <class T> T HdDermisRenderDelegate::_Setting(const TfToken& key) const {
    for (const HdRenderSettingDescriptor& d : _settingDescriptors) {
        if (d.key != key) continue;
        // A value of another numeric type (a host's float for a double) is cast; one that
        // cannot be is reported, and the default used.
        const VtValue v = GetRenderSetting(key);
        if (v.IsEmpty()) return d.defaultValue.Get<T>();
        if (v.IsHolding<T>()) return v.UncheckedGet<T>();
        const VtValue cast = VtValue::Cast<T>(v);
        if (!cast.IsEmpty()) return cast.UncheckedGet<T>();
        TF_WARN("Dermis: render setting %s holds a %s, not a %s; using its default", key.GetText(),
                v.GetTypeName().c_str(), d.defaultValue.GetTypeName().c_str());
        return d.defaultValue.Get<T>();
    }
    TF_CODING_ERROR("Dermis: setting %s has no descriptor", key.GetText());
    return T();
}

void HdDermisRenderDelegate::ReadSettings(dermis::RenderSettings* s,
                                          HdDermisSceneOptions* scene) const {
    s->samplesPerPixel = _Setting<int>(HdRenderSettingsTokens->convergedSamplesPerPixel);
    s->maxDepth = _Setting<int>(HdDermisRenderSettingsTokens->maxDepth);
    s->seed = uint64_t(std::max(0, _Setting<int>(HdDermisRenderSettingsTokens->seed)));
    s->threads = _Setting<int>(HdDermisRenderSettingsTokens->threads);
    const std::string mode = _Setting<std::string>(HdDermisRenderSettingsTokens->shadingMode);
    dermis::ShadingMode m;
    if (mode == "material")
        s->shading.mode.reset();
    else if (dermis::parseShadingMode(mode, &m))
        s->shading.mode = m;
    else
        TF_WARN("Dermis: dermis:shadingMode '%s' is not material, %s; each material renders in "
                "its own mode",
                mode.c_str(), dermis::shadingModeNameList().c_str());
    const std::string choice = _Setting<std::string>(HdDermisRenderSettingsTokens->normalMapChoice);
    if (!dermis::parseNormalMapChoice(choice, &s->shading.normalMapChoice))
        TF_WARN("Dermis: dermis:normalMapChoice '%s' is not %s", choice.c_str(),
                dermis::normalMapChoiceNameList().c_str());
    scene->domeVisibleToCamera = _Setting<bool>(HdRenderSettingsTokens->domeLightCameraVisibility);
    const double mpu = _Setting<double>(HdDermisRenderSettingsTokens->metersPerUnit);
    if (!(mpu > 0) || !std::isfinite(mpu))
        TF_WARN("Dermis: dermis:metersPerUnit %g is not a positive length; using centimetres", mpu);
    scene->unitsPerMm = dermis::unitsPerMmFromMetersPerUnit(mpu);
}

VtDictionary HdDermisRenderDelegate::GetRenderStats() const {
    VtDictionary stats;
    stats[HdPerfTokens->numCompletedSamples.GetString()] = _renderer->GetCompletedSamples();
    stats["dermis:converged"] = _renderer->IsConverged();
    // Progress under the names hosts read (Houdini's stats, Cycles' and Arnold's delegates).
    const int target = _Setting<int>(HdRenderSettingsTokens->convergedSamplesPerPixel);
    const double fraction = _renderer->IsConverged() ? 1.0
                            : target > 0
                                ? std::min(1.0, double(_renderer->GetCompletedSamples()) / target)
                                : 0.0;
    stats["percentDone"] = 100.0 * fraction;
    stats["fractionDone"] = fraction;
    stats["rendererName"] = std::string("Dermis");
    const HdDermisRenderTimes times = _renderer->GetTimes();
    stats["totalClockTime"] = times.total;
    stats["peakMemory"] = int64_t(dermis::peakResidentBytes()); // the process's, in bytes
    stats["totalMemory"] = int64_t(dermis::residentBytes());
    // Where the time to the first image went (seconds; 0 where a step did not run).
    stats["dermis:syncSeconds"] = times.sync;
    stats["dermis:sceneSeconds"] = times.scene;
    stats["dermis:worldSeconds"] = times.world;
    stats["dermis:setupSeconds"] = times.setup;
    stats["dermis:firstPassSeconds"] = times.firstPass;
    stats["dermis:firstImageSeconds"] = times.firstImage;
    stats["dermis:firstImageBlock"] = times.firstImageBlock;
    // Defects, counted instead of hidden (each should stay 0).
    const dermis::PathCounters counters = _renderer->GetCounters();
    stats["dermis:droppedSamples"] = int64_t(counters.nonFiniteSamples);
    stats["dermis:negativeSamples"] = int64_t(counters.negativeSamples);
    // How the last scene edit was absorbed: meshes whose BVH was built, refitted or reused.
    const dermis::WorldStats world = _renderer->GetWorldStats();
    stats["dermis:meshesBuilt"] = world.geometry.built;
    stats["dermis:meshesRefit"] = world.geometry.refit;
    stats["dermis:meshesReused"] = world.geometry.reused;
    // Meshes placed once, in the kept scene: made, refitted (moved), kept as they were.
    stats["dermis:placedMeshesBuilt"] = world.geometry.placedBuilt;
    stats["dermis:placedMeshesRefit"] = world.geometry.placedRefit;
    stats["dermis:placedMeshesKept"] = world.geometry.placedKept;
    // Triangles the scene's meshes have, and the ones traced (refined, every placement counted).
    stats["dermis:inputTriangles"] = int64_t(world.inputTriangles);
    stats["dermis:triangles"] = int64_t(world.outputTriangles);
    stats["dermis:textureSeconds"] = world.textureSeconds;
    stats["dermis:refineSeconds"] = world.refineSeconds;
    stats["dermis:bvhSeconds"] = world.bvhSeconds;
    // In-memory packed normal sets, and texture versions the last edit no longer needed.
    stats["dermis:textureMegabytes"] = double(world.textureBytes) / 1e6;
    stats["dermis:texturesReleased"] = int(world.texturesReleased);
    VtDictionary perMaterial; // the in-memory normal set of each material that has one
    for (const dermis::WorldStats::MaterialMemory& m : world.materialMemory)
        perMaterial[m.material] = double(m.normalSetBytes) / 1e6;
    stats["dermis:normalSetMegabytes"] = perMaterial;
    return stats;
}

HdAovDescriptor HdDermisRenderDelegate::GetDefaultAovDescriptor(TfToken const& name) const {
    if (name == HdAovTokens->color)
        return HdAovDescriptor(HdFormatFloat32Vec4, false, VtValue(GfVec4f(0)));
    if (name == HdAovTokens->depth) return HdAovDescriptor(HdFormatFloat32, false, VtValue(1.0f));
    if (name == HdAovTokens->normal || name == kAlbedoAov)
        return HdAovDescriptor(HdFormatFloat32Vec3, false, VtValue(GfVec3f(0)));
    if (name == HdAovTokens->primId || name == HdAovTokens->instanceId ||
        name == HdAovTokens->elementId)
        return HdAovDescriptor(HdFormatInt32, false, VtValue(-1));
    // Primvar AOVs: the texture coordinates the materials read, and any primvar (three
    // components, as hdEmbree gives them; a host may bind a buffer of another size).
    static const TfToken st = HdAovTokensMakePrimvar(TfToken("st"));
    if (name == st) return HdAovDescriptor(HdFormatFloat32Vec2, false, VtValue(GfVec2f(0)));
    std::string primvar;
    if (HdDermisPrimvarAov(name, &primvar))
        return HdAovDescriptor(HdFormatFloat32Vec3, false, VtValue(GfVec3f(0)));
    return HdAovDescriptor(); // invalid: hosts drop the AOV
}

TfToken HdDermisRenderDelegate::GetMaterialBindingPurpose() const {
    return HdTokens->full;
}

bool HdDermisRenderDelegate::Pause() {
    _renderThread.PauseRender();
    _paused = true;
    return true;
}

bool HdDermisRenderDelegate::Resume() {
    _renderThread.ResumeRender();
    _paused = false;
    return true;
}

bool HdDermisRenderDelegate::Stop(bool) {
    // Always blocking: the engine leaves within one tile of work.
    _param->StopRender();
    _stopped = true;
    return true;
}

bool HdDermisRenderDelegate::Restart() {
    _stopped = false;
    _param->RequestRestart();
    return true;
}

HdRenderPassSharedPtr
HdDermisRenderDelegate::CreateRenderPass(HdRenderIndex* index,
                                         HdRprimCollection const& collection) {
    return std::make_shared<HdDermisRenderPass>(index, collection, this);
}

HdInstancer* HdDermisRenderDelegate::CreateInstancer(HdSceneDelegate* delegate, SdfPath const& id) {
    return new HdDermisInstancer(delegate, id);
}

void HdDermisRenderDelegate::DestroyInstancer(HdInstancer* instancer) {
    delete instancer;
}

HdRprim* HdDermisRenderDelegate::CreateRprim(TfToken const& typeId, SdfPath const& rprimId) {
    using Kind = dermis::hydra::ImplicitSurfaceInput::Kind;
    if (typeId == HdPrimTypeTokens->mesh) return new HdDermisMesh(rprimId);
    if (typeId == HdPrimTypeTokens->sphere) return new HdDermisMesh(rprimId, Kind::Sphere);
    if (typeId == HdPrimTypeTokens->cylinder) return new HdDermisMesh(rprimId, Kind::Cylinder);
    if (typeId == HdPrimTypeTokens->cone) return new HdDermisMesh(rprimId, Kind::Cone);
    if (typeId == HdPrimTypeTokens->capsule) return new HdDermisMesh(rprimId, Kind::Capsule);
    TF_CODING_ERROR("Dermis: unknown Rprim type %s", typeId.GetText());
    return nullptr;
}

void HdDermisRenderDelegate::DestroyRprim(HdRprim* rprim) {
    delete rprim;
}

HdSprim* HdDermisRenderDelegate::CreateSprim(TfToken const& typeId, SdfPath const& sprimId) {
    if (typeId == HdPrimTypeTokens->camera) return new HdCamera(sprimId);
    if (typeId == HdPrimTypeTokens->material) return new HdDermisMaterial(sprimId);
    if (typeId == HdPrimTypeTokens->extComputation) return new HdExtComputation(sprimId);
    if (auto type = _LightType(typeId)) return new HdDermisLight(sprimId, *type);
    TF_CODING_ERROR("Dermis: unknown Sprim type %s", typeId.GetText());
    return nullptr;
}

HdSprim* HdDermisRenderDelegate::CreateFallbackSprim(TfToken const& typeId) {
    return CreateSprim(typeId, SdfPath::EmptyPath());
}

void HdDermisRenderDelegate::DestroySprim(HdSprim* sprim) {
    delete sprim;
}

HdBprim* HdDermisRenderDelegate::CreateBprim(TfToken const& typeId, SdfPath const& bprimId) {
    if (typeId == HdPrimTypeTokens->renderBuffer) return new HdDermisRenderBuffer(bprimId);
    if (typeId == HdPrimTypeTokens->renderSettings)
        return new HdDermisRenderSettings(bprimId, this);
    TF_CODING_ERROR("Dermis: unknown Bprim type %s", typeId.GetText());
    return nullptr;
}

HdBprim* HdDermisRenderDelegate::CreateFallbackBprim(TfToken const& typeId) {
    return CreateBprim(typeId, SdfPath::EmptyPath());
}

void HdDermisRenderDelegate::DestroyBprim(HdBprim* bprim) {
    delete bprim;
}

void HdDermisRenderDelegate::CommitResources(HdChangeTracker*) {}

PXR_NAMESPACE_CLOSE_SCOPE
