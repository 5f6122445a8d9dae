// Drives the engine from the render thread: builds a World from the render
// param's mirror when the scene version moved, renders progressive passes
// with a Renderer, and after each pass writes the Film's AOVs into the bound
// render buffers. Its configuration is only changed while the thread is
// stopped (by the render pass).
#pragma once

#include "renderParam.h"

#include "render/renderer.h"

#include "pxr/base/gf/rect2i.h"
#include "pxr/imaging/hd/renderPass.h"
#include "pxr/imaging/hd/renderThread.h"
#include "pxr/pxr.h"

#include <atomic>
#include <chrono>
#include <memory>
#include <mutex>

PXR_NAMESPACE_OPEN_SCOPE

// The primvar a "primvars:NAME" AOV shows, other than st (the engine's uv AOV); false for the
// other AOVs.
bool HdDermisPrimvarAov(const TfToken& aovName, std::string* primvar);

struct HdDermisRenderConfig {
    dermis::RenderSettings settings;
    dermis::CameraDesc camera;
    dermis::hydra::Matrix4d projection{}; // for the depth AOV
    GfRect2i dataWindow;                  // y-down, inside the buffers
    // The whole frame when the data window is a tile of it (renderPass.cpp's _FrameOf): the
    // camera covers imageSize pixels and only the data window is rendered, bit for bit as in
    // the whole frame. (0, 0): the data window is the image.
    GfVec2i imageSize{0, 0};
    HdRenderPassAovBindingVector bindings;
    TfTokenVector renderTags;
    HdDermisSceneOptions scene;
    double syncSeconds = 0; // Hydra's sync of the edits this render starts from (the pass's)
};

// Where a render's time went, from the render thread's start to its first image (the stats'
// dermis:*Seconds), and how far it is.
struct HdDermisRenderTimes {
    double sync = 0;       // the prims' Syncs, from the first edit to the render pass
    double scene = 0;      // the mirror to an engine scene (0: the World was still current)
    double world = 0;      // World::build: textures, refinement, BVH (WorldStats has each)
    double setup = 0;      // the Renderer: the irradiance passes and tables its modes need
    double firstPass = 0;  // the pass that gave the first image
    double firstImage = 0; // from the render's start to its first image (0: none yet)
    // The first image's pixels per side of a block that one path shows: 1 for a pass of samples,
    // more for a preview (dermis::Renderer::renderPreview).
    int firstImageBlock = 0;
    double total = 0; // from the render's start to now, or to its end once finished
};

class HdDermisRenderer {
  public:
    explicit HdDermisRenderer(HdDermisRenderParam* param) : _param(param) {}

    // Only while the render thread is stopped.
    void SetConfig(const HdDermisRenderConfig& config) { _config = config; }
    const HdDermisRenderConfig& GetConfig() const { return _config; }

    // The render thread's callback.
    void Render(HdRenderThread* thread);

    int GetCompletedSamples() const { return _completedSamples.load(); }
    bool IsConverged() const { return _converged.load(); }
    // How the last World was built (meshes built, refitted, reused; times). Any thread.
    dermis::WorldStats GetWorldStats() const {
        std::lock_guard<std::mutex> lock(_statsMutex);
        return _worldStats;
    }
    void MarkUnconverged() {
        _converged = false;
        _completedSamples = 0;
    }
    // Samples of the current render that were NaN or infinite (dropped) and negative
    // (clamped): defects, reported in the render stats. Any thread.
    dermis::PathCounters GetCounters() const {
        std::lock_guard<std::mutex> lock(_statsMutex);
        return _counters;
    }
    HdDermisRenderTimes GetTimes() const;

  private:
    bool _UpdateWorld();
    void _WriteAovs(const dermis::Film& film) const;

    HdDermisRenderParam* _param;
    HdDermisRenderConfig _config;
    // Before _world: the World's meshes live on the cache's device.
    dermis::GeometryCache _geometry;
    std::shared_ptr<dermis::TextureStore> _textures = std::make_shared<dermis::TextureStore>();
    std::unique_ptr<dermis::World> _world;
    int _worldVersion = -1;
    TfTokenVector _worldTags;
    HdDermisSceneOptions _worldScene;
    std::map<SdfPath, int> _worldImplicitSegments; // the World's implicit tessellations
    std::map<std::string, int> _aovPrimvarSlots;   // of _world's scene
    std::atomic<int> _completedSamples{0};
    std::atomic<bool> _converged{false};
    mutable std::mutex _statsMutex;
    dermis::WorldStats _worldStats;
    dermis::PathCounters _counters;
    HdDermisRenderTimes _times;
    std::chrono::steady_clock::time_point _start;
    bool _running = false; // _times.total still grows
};

PXR_NAMESPACE_CLOSE_SCOPE
