#include "renderPass.h"

#include "renderBuffer.h"
#include "renderDelegate.h"

#include "convert.h"
#include "products.h"

#include "pxr/imaging/cameraUtil/conformWindow.h"
#include "pxr/imaging/hd/camera.h"
#include "pxr/imaging/hd/renderIndex.h"
#include "pxr/imaging/hd/renderPassState.h"
#include "pxr/imaging/hd/tokens.h"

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
    if (!_products.empty()) return _product >= _products.size();
    if (_config.bindings.empty()) return _delegate->GetRenderer()->IsConverged();
    for (const HdRenderPassAovBinding& b : _config.bindings)
        if (b.renderBuffer && !b.renderBuffer->IsConverged()) return false;
    return true;
}

HdDermisRenderPass::Frame
HdDermisRenderPass::_FrameOfState(HdRenderPassStateSharedPtr const& state) const {
    Frame f;
    f.proj = state->GetProjectionMatrix();
    f.imageSize = _FrameOf(state, &f.proj);
    f.view = state->GetWorldToViewMatrix();
    f.camera = state->GetCamera();
    f.dataWindow = _DataWindow(state);
    f.bindings = state->GetAovBindings();
    return f;
}

HdRenderSettings::RenderProducts HdDermisRenderPass::_ActiveProducts() const {
    HdRenderIndex* index = GetRenderIndex();
    const TfToken& type = HdPrimTypeTokens->renderSettings;
    if (!index->IsBprimTypeSupported(type)) return {};
    for (const SdfPath& id : index->GetBprimSubtree(type, SdfPath::AbsoluteRootPath()))
        if (auto* s = dynamic_cast<HdRenderSettings*>(index->GetBprim(type, id));
            s && s->IsActive())
            return s->GetRenderProducts();
    return {};
}

bool HdDermisRenderPass::_FrameOfProducts(HdRenderSettings::RenderProducts const& products,
                                          Frame* frame) {
    const bool edited = products != _products;
    if (edited) { // new or edited products: from the first again
        _products = products;
        _product = 0;
    } else if (_product < _products.size() && _delegate->GetRenderer()->IsConverged()) {
        _WriteProduct();
        ++_product;
    } else {
        *frame = _productFrame;
        return _product < _products.size();
    }
    while (_product < _products.size() && !_SetUpProduct(&_productFrame))
        ++_product;
    *frame = _productFrame;
    return _product < _products.size();
}

bool HdDermisRenderPass::_SetUpProduct(Frame* frame) {
    // The render thread may be writing the previous product's buffers.
    _delegate->GetDermisRenderParam()->StopRender();
    _productBuffers.clear();
    _productVars.clear();
    *frame = Frame();
    const HdRenderSettings::RenderProduct& p = _products[_product];
    const char* where = p.productPath.GetText();
    static const TfToken raster("raster");
    if (!p.type.IsEmpty() && p.type != raster) {
        TF_WARN("Dermis: render product '%s': type '%s' is not raster; skipped", where,
                p.type.GetText());
        return false;
    }
    if (p.name.IsEmpty()) {
        TF_WARN("Dermis: render product '%s' has no productName; skipped", where);
        return false;
    }
    const GfVec2i size = p.resolution;
    if (size[0] < 1 || size[1] < 1 || size[0] > 16384 || size[1] > 16384) {
        TF_WARN("Dermis: render product '%s': resolution %dx%d is not within 1..16384; skipped",
                where, size[0], size[1]);
        return false;
    }
    const HdCamera* camera = p.cameraPath.IsEmpty()
                                 ? nullptr
                                 : dynamic_cast<const HdCamera*>(GetRenderIndex()->GetSprim(
                                       HdPrimTypeTokens->camera, p.cameraPath));
    if (!camera) {
        TF_WARN("Dermis: render product '%s': camera '%s' is not a camera of the scene; skipped",
                where, p.cameraPath.GetText());
        return false;
    }
    // An unauthored data window reaches Hydra as the empty range: the whole image.
    const dermis::PixelWindow window =
        p.dataWindowNDC == GfRange2f() ? dermis::PixelWindow{0, 0, size[0], size[1]}
                                       : HdDermisProductPixels(p.dataWindowNDC, size[0], size[1]);
    if (window.empty()) {
        TF_WARN("Dermis: render product '%s': its data window holds no pixel; skipped", where);
        return false;
    }
    for (const HdRenderSettings::RenderProduct::RenderVar& var : p.renderVars) {
        const std::string aov = HdDermisRenderVarAov(var.sourceName, var.sourceType);
        const HdAovDescriptor desc =
            aov.empty() ? HdAovDescriptor() : _delegate->GetDefaultAovDescriptor(TfToken(aov));
        if (desc.format == HdFormatInvalid) {
            TF_WARN("Dermis: render var '%s' names no AOV of Dermis ('%s')%s; skipped",
                    var.varPath.GetText(), var.sourceName.c_str(),
                    aov.empty() ? " (light path expressions are not supported)" : "");
            continue;
        }
        auto buffer = std::make_unique<HdDermisRenderBuffer>(var.varPath);
        buffer->Allocate(GfVec3i(size[0], size[1], 1), desc.format, false);
        HdRenderPassAovBinding binding;
        binding.aovName = TfToken(aov);
        binding.renderBuffer = buffer.get();
        binding.clearValue = desc.clearValue;
        binding.aovSettings = desc.aovSettings;
        frame->bindings.push_back(binding);
        _productBuffers.push_back(std::move(buffer));
        _productVars.push_back(var.varPath.GetName());
    }
    if (frame->bindings.empty()) {
        TF_WARN("Dermis: render product '%s': no render var to render; skipped", where);
        return false;
    }
    for (const auto& [name, value] : p.namespacedSettings)
        _delegate->SetRenderSetting(TfToken(name), value);
    frame->camera = camera;
    frame->view = camera->GetTransform().GetInverse();
    const double pixelAspect = dermis::hydra::productPixelAspect(p.pixelAspectRatio);
    frame->proj = CameraUtilConformedWindow(camera->ComputeProjectionMatrix(),
                                            HdDermisConformPolicy(p.aspectRatioConformPolicy),
                                            pixelAspect * size[0] / size[1]);
    frame->imageSize = size;
    frame->dataWindow = GfRect2i(GfVec2i(window.x0, window.y0), window.width(), window.height());
    return true;
}

void HdDermisRenderPass::_WriteProduct() {
    const HdRenderSettings::RenderProduct& p = _products[_product];
    std::vector<HdDermisProductLayer> layers;
    std::string vars;
    for (size_t i = 0; i < _productBuffers.size(); ++i) {
        layers.push_back({_productVars[i], _productFrame.bindings[i].aovName.GetString(),
                          HdDermisReadBuffer(_productBuffers[i].get())});
        vars += (i ? ", " : "") + _productVars[i];
    }
    const GfRect2i& d = _productFrame.dataWindow;
    const dermis::PixelWindow window{d.GetMinX(), d.GetMinY(), d.GetMaxX() + 1, d.GetMaxY() + 1};
    if (const std::string e = HdDermisWriteProduct(p.name.GetString(), layers, window); !e.empty())
        TF_WARN("Dermis: render product '%s': %s", p.productPath.GetText(), e.c_str());
    else
        TF_STATUS("Dermis: wrote render product '%s' to %s (%s)", p.productPath.GetText(),
                  p.name.GetText(), vars.c_str());
}

void HdDermisRenderPass::_LeaveProductMode() {
    if (_products.empty()) return;
    _delegate->GetDermisRenderParam()->StopRender(); // before its buffers go
    _products.clear();
    _product = 0;
    _productBuffers.clear();
    _productVars.clear();
    _productFrame = Frame();
}

void HdDermisRenderPass::_Execute(HdRenderPassStateSharedPtr const& state,
                                  TfTokenVector const& renderTags) {
    HdDermisRenderParam* param = _delegate->GetDermisRenderParam();
    bool restart = !_started;

    // The frame: the host's (its bindings), or the active settings prim's products when the
    // host binds no AOVs.
    Frame frame;
    const HdRenderSettings::RenderProducts products =
        state->GetAovBindings().empty() ? _ActiveProducts() : HdRenderSettings::RenderProducts();
    if (products.empty()) {
        _LeaveProductMode();
        frame = _FrameOfState(state);
    } else if (!_FrameOfProducts(products, &frame)) {
        return; // every product is written
    }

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
    // state, or the product's) plus the lens parameters the matrices do not carry.
    const GfMatrix4d& proj = frame.proj;
    const GfVec2i imageSize = frame.imageSize;
    const GfMatrix4d& view = frame.view;
    if (imageSize != _config.imageSize) {
        _config.imageSize = imageSize;
        restart = true;
    }
    const HdCamera* camera = frame.camera;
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
    const GfRect2i dataWindow = frame.dataWindow;
    if (dataWindow != _config.dataWindow) {
        _config.dataWindow = dataWindow;
        restart = true;
    }
    const HdRenderPassAovBindingVector& bindings = frame.bindings;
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
