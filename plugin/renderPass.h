// The render pass: turns the pass state (camera matrices, framing, AOV
// bindings, render tags) and the delegate's settings into the renderer's
// configuration, and restarts the render thread only when one of them, or
// the scene, changed.
#pragma once

#include "renderer.h"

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
    HdDermisRenderDelegate* _delegate;
    HdDermisRenderConfig _config;
    bool _started = false;
    int _sceneVersion = -1, _restartVersion = -1;
    unsigned int _settingsVersion = ~0u;
    GfMatrix4d _view{0.0}, _proj{0.0};
    float _fStop = 0, _focusDistance = 0, _focalLength = 0;
};

PXR_NAMESPACE_CLOSE_SCOPE
