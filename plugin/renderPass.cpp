#include "renderPass.h"

#include "renderBuffer.h"
#include "renderDelegate.h"

#include "convert.h"

#include "pxr/imaging/cameraUtil/conformWindow.h"
#include "pxr/imaging/hd/camera.h"
#include "pxr/imaging/hd/renderPassState.h"

#include <cmath>

PXR_NAMESPACE_OPEN_SCOPE

namespace {

GfRect2i _DataWindow(const HdRenderPassStateSharedPtr& state) {
    const CameraUtilFraming& framing = state->GetFraming();
    if (framing.IsValid()) return framing.dataWindow;
    const GfVec4f vp = state->GetViewport(); // legacy clients
    return GfRect2i(GfVec2i(int(vp[0]), int(vp[1])), int(vp[2]), int(vp[3]));
}

// When the framing's display window is whole pixels [0, W) x [0, H) that hold the data window
// (the whole frame, or a tile or crop of it as dermis-hdrender --tile and hosts' crop windows
// set it) and the pass has a camera prim: the frame's size and its projection, the camera's
// own conformed to the display window. A frame and each of its tiles then have the same
// projection, so a tile's rays are the frame's to the bit (the pass state's projection is
// re-framed to each data window). Otherwise (0, 0): the data window is the image, with the
// pass state's projection.
GfVec2i _FrameOf(const HdRenderPassStateSharedPtr& state, GfMatrix4d* projection) {
    const CameraUtilFraming& f = state->GetFraming();
    const HdCamera* camera = state->GetCamera();
    if (!f.IsValid() || !camera) return GfVec2i(0);
    const GfVec2f lo = f.displayWindow.GetMin(), hi = f.displayWindow.GetMax();
    if (lo != GfVec2f(0) || hi[0] != std::floor(hi[0]) || hi[1] != std::floor(hi[1]) || hi[0] < 1 ||
        hi[1] < 1 || hi[0] > 65536 || hi[1] > 65536)
        return GfVec2i(0);
    const GfVec2i size{int(hi[0]), int(hi[1])};
    const GfRect2i& d = f.dataWindow;
    if (d.GetMinX() < 0 || d.GetMinY() < 0 || d.GetMaxX() >= size[0] || d.GetMaxY() >= size[1])
        return GfVec2i(0);
    *projection =
        CameraUtilConformedWindow(camera->ComputeProjectionMatrix(), state->GetWindowPolicy(),
                                  f.pixelAspectRatio * double(size[0]) / size[1]);
    return size;
}

bool _SameSettings(const dermis::RenderSettings& a, const dermis::RenderSettings& b) {
    return a.samplesPerPixel == b.samplesPerPixel && a.maxDepth == b.maxDepth && a.seed == b.seed &&
           a.threads == b.threads && a.shading.mode == b.shading.mode &&
           a.shading.normalMapChoice == b.shading.normalMapChoice;
}

} // namespace

HdDermisRenderPass::HdDermisRenderPass(HdRenderIndex* index, HdRprimCollection const& collection,
                                       HdDermisRenderDelegate* delegate)
    : HdRenderPass(index, collection), _delegate(delegate) {}

HdDermisRenderPass::~HdDermisRenderPass() {
    // The renderer may hold bindings to buffers this pass's client owns.
    _delegate->GetDermisRenderParam()->StopRender();
    HdDermisRenderConfig none = _delegate->GetRenderer()->GetConfig();
    none.bindings.clear();
    _delegate->GetRenderer()->SetConfig(none);
}

bool HdDermisRenderPass::IsConverged() const {
    if (_config.bindings.empty()) return _delegate->GetRenderer()->IsConverged();
    for (const HdRenderPassAovBinding& b : _config.bindings)
        if (b.renderBuffer && !b.renderBuffer->IsConverged()) return false;
    return true;
}

void HdDermisRenderPass::_Execute(HdRenderPassStateSharedPtr const& state,
                                  TfTokenVector const& renderTags) {
    HdDermisRenderParam* param = _delegate->GetDermisRenderParam();
    bool restart = !_started;

    // The scene, or an explicit restart request (render buffers, Restart()).
    const int sceneVersion = param->GetSceneVersion(), restartVersion = param->GetRestartVersion();
    restart |= sceneVersion != _sceneVersion || restartVersion != _restartVersion;

    // Settings are re-read only when their version moved, so that an
    // unchanged setting never restarts a converging image.
    const unsigned int settingsVersion = _delegate->GetRenderSettingsVersion();
    if (settingsVersion != _settingsVersion) {
        dermis::RenderSettings s = _config.settings;
        HdDermisSceneOptions scene = _config.scene;
        _delegate->ReadSettings(&s, &scene);
        restart |= !_SameSettings(s, _config.settings) || scene != _config.scene;
        _config.settings = s;
        _config.scene = scene;
        _settingsVersion = settingsVersion;
    }

    // Camera: matrices (with framing and window policy applied by the pass
    // state) plus the lens parameters the matrices do not carry.
    GfMatrix4d proj = state->GetProjectionMatrix();
    const GfVec2i imageSize = _FrameOf(state, &proj);
    const GfMatrix4d view = state->GetWorldToViewMatrix();
    if (imageSize != _config.imageSize) {
        _config.imageSize = imageSize;
        restart = true;
    }
    const HdCamera* camera = state->GetCamera();
    const float fStop = camera ? camera->GetFStop() : 0.0f;
    const float focus = camera ? camera->GetFocusDistance() : 0.0f;
    const float focal = camera ? camera->GetFocalLength() : 0.0f;
    if (view != _view || proj != _proj || fStop != _fStop || focus != _focusDistance ||
        focal != _focalLength) {
        _view = view;
        _proj = proj;
        _fStop = fStop;
        _focusDistance = focus;
        _focalLength = focal;
        _config.projection = HdDermis::ToMatrix(proj);
        _config.camera = dermis::hydra::cameraFromHydra(HdDermis::ToMatrix(view),
                                                        _config.projection, fStop, focus, focal);
        restart = true;
    }
    const GfRect2i dataWindow = _DataWindow(state);
    if (dataWindow != _config.dataWindow) {
        _config.dataWindow = dataWindow;
        restart = true;
    }
    const HdRenderPassAovBindingVector& bindings = state->GetAovBindings();
    if (bindings != _config.bindings) {
        _config.bindings = bindings;
        // The primvars the AOVs show: the meshes carry them into the World.
        _config.scene.aovPrimvars.clear();
        std::string primvar;
        for (const HdRenderPassAovBinding& b : bindings)
            if (HdDermisPrimvarAov(b.aovName, &primvar)) _config.scene.aovPrimvars.insert(primvar);
        restart = true;
    }
    if (renderTags != _config.renderTags) {
        _config.renderTags = renderTags;
        restart = true;
    }
    if (!restart) return;

    param->StopRender();
    _started = true;
    _sceneVersion = sceneVersion;
    _restartVersion = restartVersion;
    HdDermisRenderer* renderer = _delegate->GetRenderer();
    _config.syncSeconds = param->TakeSyncSeconds();
    renderer->SetConfig(_config);
    renderer->MarkUnconverged();
    for (const HdRenderPassAovBinding& b : _config.bindings) {
        if (auto* buffer = dynamic_cast<HdDermisRenderBuffer*>(b.renderBuffer)) {
            buffer->SetConverged(false);
            buffer->Clear(b.clearValue);
        }
    }
    if (!_delegate->IsStopped()) _delegate->GetRenderThread()->StartRender();
}

PXR_NAMESPACE_CLOSE_SCOPE
