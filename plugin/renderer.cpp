#include "renderer.h"

#include "renderBuffer.h"

#include "core/clock.h"
#include "render/framing.h"

#include "pxr/base/tf/diagnostic.h"
#include "pxr/imaging/hd/aov.h"
#include "pxr/imaging/hd/tokens.h"

#include <chrono>
#include <thread>

PXR_NAMESPACE_OPEN_SCOPE

namespace {

bool _AovOf(const TfToken& name, dermis::Aov* aov) {
    static const TfToken albedo("albedo"), st = HdAovTokensMakePrimvar(TfToken("st"));
    if (name == HdAovTokens->color)
        *aov = dermis::Aov::Color;
    else if (name == HdAovTokens->depth)
        *aov = dermis::Aov::Depth;
    else if (name == HdAovTokens->normal)
        *aov = dermis::Aov::Normal;
    else if (name == HdAovTokens->primId)
        *aov = dermis::Aov::PrimId;
    else if (name == HdAovTokens->instanceId)
        *aov = dermis::Aov::InstanceId;
    else if (name == HdAovTokens->elementId)
        *aov = dermis::Aov::ElementId;
    else if (name == albedo)
        *aov = dermis::Aov::Albedo;
    else if (name == st)
        *aov = dermis::Aov::Uv;
    else
        return false;
    return true;
}

} // namespace

bool HdDermisPrimvarAov(const TfToken& aovName, std::string* primvar) {
    const HdParsedAovToken parsed(aovName);
    if (!parsed.isPrimvar || parsed.name == TfToken("st")) return false;
    *primvar = parsed.name.GetString();
    return true;
}

HdDermisRenderTimes HdDermisRenderer::GetTimes() const {
    std::lock_guard<std::mutex> lock(_statsMutex);
    HdDermisRenderTimes t = _times;
    if (_running) t.total = dermis::secondsSince(_start);
    return t;
}

bool HdDermisRenderer::_UpdateWorld() {
    const int version = _param->GetSceneVersion();
    // Implicit surfaces are tessellated for the whole frame's view: a camera move that changes
    // a tessellation's segments makes the World stale.
    dermis::hydra::ImplicitView view;
    view.camera = _config.camera;
    view.width = _config.imageSize[0] > 0 ? _config.imageSize[0] : _config.dataWindow.GetWidth();
    view.height = _config.imageSize[0] > 0 ? _config.imageSize[1] : _config.dataWindow.GetHeight();
    std::map<SdfPath, int> implicitSegments = _param->ImplicitSegments(view);
    if (_world && version == _worldVersion && _config.renderTags == _worldTags &&
        _config.scene == _worldScene && implicitSegments == _worldImplicitSegments)
        return true;
    const auto t0 = std::chrono::steady_clock::now();
    std::map<std::string, int> aovPrimvarSlots;
    dermis::SceneDesc scene =
        _param->BuildScene(_config.renderTags, _config.scene, implicitSegments, &aovPrimvarSlots);
    dermis::ensureLight(scene);
    const double sceneSeconds = dermis::secondsSince(t0);
    const auto t1 = std::chrono::steady_clock::now();
    // Release the old World first: the cache refits only meshes that no World still reads.
    _world.reset();
    auto world = std::make_unique<dermis::World>();
    std::string error;
    dermis::WorldOptions options;
    options.cache = &_geometry;
    options.textures = _textures;
    if (!world->build(scene, options, &error)) {
        TF_RUNTIME_ERROR("Dermis: %s", error.c_str());
        return false;
    }
    {
        std::lock_guard<std::mutex> lock(_statsMutex);
        _worldStats = world->stats();
        _times.scene = sceneSeconds;
        _times.world = dermis::secondsSince(t1);
    }
    _world = std::move(world);
    _aovPrimvarSlots = std::move(aovPrimvarSlots);
    _worldVersion = version;
    _worldTags = _config.renderTags;
    _worldScene = _config.scene;
    _worldImplicitSegments = std::move(implicitSegments);
    return true;
}

void HdDermisRenderer::_WriteAovs(const dermis::Film& film) const {
    const int x0 = _config.dataWindow.GetMinX(), y0 = _config.dataWindow.GetMinY();
    const dermis::PixelWindow window{x0, y0, x0 + _config.dataWindow.GetWidth(),
                                     y0 + _config.dataWindow.GetHeight()};
    for (const HdRenderPassAovBinding& b : _config.bindings) {
        auto* buffer = dynamic_cast<HdDermisRenderBuffer*>(b.renderBuffer);
        if (!buffer) continue;
        dermis::Aov aov;
        std::string primvar;
        if (_AovOf(b.aovName, &aov)) {
            dermis::Image image = film.resolve(aov);
            if (aov == dermis::Aov::Depth)
                for (float& d : image.pixels)
                    d = dermis::hydra::hydraDepth(_config.projection, d);
            buffer->WriteImage(image, window, film.block());
        } else if (HdDermisPrimvarAov(b.aovName, &primvar) && _world) {
            auto slot = _aovPrimvarSlots.find(primvar);
            buffer->WriteImage(
                dermis::primvarAov(*_world, film,
                                   slot != _aovPrimvarSlots.end() ? slot->second : -1),
                window, film.block());
        }
    }
}

void HdDermisRenderer::Render(HdRenderThread* thread) {
    _completedSamples = 0;
    _converged = false;
    {
        std::lock_guard<std::mutex> lock(_statsMutex);
        _times = HdDermisRenderTimes();
        _times.sync = _config.syncSeconds;
        _start = std::chrono::steady_clock::now();
        _running = true;
    }
    // However the render ends (converged, stopped, nothing to render), the clock stops.
    struct StopClock {
        HdDermisRenderer* r;
        ~StopClock() {
            std::lock_guard<std::mutex> lock(r->_statsMutex);
            r->_times.total = dermis::secondsSince(r->_start);
            r->_running = false;
        }
    } stopClock{this};
    const int w = _config.dataWindow.GetWidth(), h = _config.dataWindow.GetHeight();
    if (w <= 0 || h <= 0 || !_UpdateWorld()) {
        _converged = true;
        return;
    }
    if (thread->IsStopRequested()) return;
    dermis::RenderSettings settings = _config.settings;
    settings.width = w;
    settings.height = h;
    settings.keepHitLocations = !_config.scene.aovPrimvars.empty();
    if (_config.imageSize[0] > 0) {
        settings.width = _config.imageSize[0];
        settings.height = _config.imageSize[1];
        const int x0 = _config.dataWindow.GetMinX(), y0 = _config.dataWindow.GetMinY();
        settings.crop = {x0, y0, x0 + w, y0 + h};
    }
    const std::string fixes = dermis::validateSettings(settings);
    if (!fixes.empty()) TF_WARN("Dermis: render settings: %s", fixes.c_str());
    dermis::Renderer renderer(
        *_world, dermis::Camera(_config.camera, settings.width, settings.height), settings);
    const auto tPass = std::chrono::steady_clock::now();
    {
        std::lock_guard<std::mutex> lock(_statsMutex);
        _times.setup = renderer.setupSeconds();
    }
    auto firstImage = [&](int block) {
        std::lock_guard<std::mutex> lock(_statsMutex);
        if (_times.firstImage > 0) return;
        _times.firstPass = dermis::secondsSince(tPass);
        _times.firstImage = dermis::secondsSince(_start);
        _times.firstImageBlock = block;
    };
    // Before the first pass, one path per block of pixels for hosts that show progress: the
    // first image in a fraction of the first pass's time. The film's passes do not use it.
    const int block = dermis::previewBlockSize(w, h);
    if (block > 1 && settings.samplesPerPixel > 1) {
        dermis::Film preview;
        if (!renderer.renderPreview(block, &preview, _param->CancelFlag())) return;
        _WriteAovs(preview);
        firstImage(block);
    }
    const bool finished = renderer.renderAll(
        [&](int done, int) {
            _WriteAovs(renderer.film());
            _completedSamples = done;
            {
                std::lock_guard<std::mutex> lock(_statsMutex);
                _counters = renderer.counters();
            }
            firstImage(1);
            // Pause between passes; a stop request ends the pause.
            while (thread->IsPauseRequested() && !thread->IsStopRequested())
                std::this_thread::sleep_for(std::chrono::milliseconds(10));
        },
        _param->CancelFlag());
    if (!finished) return;
    for (const HdRenderPassAovBinding& b : _config.bindings)
        if (auto* buffer = dynamic_cast<HdDermisRenderBuffer*>(b.renderBuffer))
            buffer->SetConverged(true);
    _converged = true;
}

PXR_NAMESPACE_CLOSE_SCOPE
