// The render pass: turns the pass state (camera matrices, framing, AOV
// bindings, render tags) and the delegate's settings into the renderer's
// configuration, and restarts the render thread only when one of them, or
// the scene, changed.
//
// A host that binds no AOVs while a render settings prim with products is the active one (a
// batch host that drives the render through the settings prim, as husk-style hosts do) gets the
// products: the pass renders each raster product in turn, with its camera, resolution, pixel
// aspect, conform policy, data window and vars, into buffers of its own, writes it to its
// productName when it has converged (products.h), and is converged once every product is.
#pragma once

#include "renderBuffer.h"
#include "renderer.h"

#include "pxr/imaging/hd/camera.h"
#include "pxr/imaging/hd/renderSettings.h"

#include "pxr/imaging/hd/renderPass.h"
#include "pxr/pxr.h"

PXR_NAMESPACE_OPEN_SCOPE

class HdDermisRenderDelegate;

class HdDermisRenderPass final : public HdRenderPass {
  public:
    HdDermisRenderPass(HdRenderIndex* index, HdRprimCollection const& collection,
                       HdDermisRenderDelegate* delegate);
    ~HdDermisRenderPass() override;

    bool IsConverged() const override;

  protected:
    void _Execute(HdRenderPassStateSharedPtr const& renderPassState,
                  TfTokenVector const& renderTags) override;
    void _MarkCollectionDirty() override {}

  private:
    // What a frame is rendered through: the pass state's camera, framing and bindings, or a
    // render product's.
    struct Frame {
        GfMatrix4d view{1.0}, proj{1.0};
        GfVec2i imageSize{0, 0};
        GfRect2i dataWindow;
        const HdCamera* camera = nullptr;
        HdRenderPassAovBindingVector bindings;
    };
    Frame _FrameOfState(HdRenderPassStateSharedPtr const& state) const;
    // The products of the active render settings prim (none: no prim is active, or it has none).
    HdRenderSettings::RenderProducts _ActiveProducts() const;
    // Product mode: the frame of the product being rendered, after writing the one that has
    // converged. False when there is nothing (more) to render.
    bool _FrameOfProducts(HdRenderSettings::RenderProducts const& products, Frame* frame);
    // Buffers and framing for _products[_product]; false (warned) for a product that cannot be
    // rendered, which is skipped.
    bool _SetUpProduct(Frame* frame);
    void _WriteProduct();
    void _LeaveProductMode();

    HdDermisRenderDelegate* _delegate;
    HdDermisRenderConfig _config;
    bool _started = false;
    int _sceneVersion = -1, _restartVersion = -1;
    unsigned int _settingsVersion = ~0u;
    GfMatrix4d _view{0.0}, _proj{0.0};
    float _fStop = 0, _focusDistance = 0, _focalLength = 0;

    // Product mode (none while a host binds AOVs).
    HdRenderSettings::RenderProducts _products;
    size_t _product = 0; // the product being rendered; _products.size(): all are written
    std::vector<std::unique_ptr<HdDermisRenderBuffer>> _productBuffers;
    std::vector<std::string> _productVars; // the render var of each buffer
    Frame _productFrame;
};

PXR_NAMESPACE_CLOSE_SCOPE
