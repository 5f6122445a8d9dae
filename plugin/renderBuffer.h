// A CPU render buffer. The render thread writes whole resolved AOV images into
// it after each pass (no per-sample accumulation here: the engine's Film
// accumulates), converting to the buffer's format. Row 0 is the bottom row,
// as Hydra expects.
#pragma once

#include "core/image.h"
#include "render/film.h"

#include "pxr/imaging/hd/renderBuffer.h"
#include "pxr/pxr.h"

#include <atomic>
#include <vector>

PXR_NAMESPACE_OPEN_SCOPE

class HdDermisRenderBuffer final : public HdRenderBuffer {
  public:
    explicit HdDermisRenderBuffer(SdfPath const& id) : HdRenderBuffer(id) {}
    ~HdDermisRenderBuffer() override = default;

    void Sync(HdSceneDelegate* sceneDelegate, HdRenderParam* renderParam,
              HdDirtyBits* dirtyBits) override;
    void Finalize(HdRenderParam* renderParam) override;

    bool Allocate(GfVec3i const& dimensions, HdFormat format, bool multiSampled) override;
    unsigned int GetWidth() const override { return _width; }
    unsigned int GetHeight() const override { return _height; }
    unsigned int GetDepth() const override { return 1; }
    HdFormat GetFormat() const override { return _format; }
    bool IsMultiSampled() const override { return false; }
    void* Map() override {
        ++_mappers;
        return _data.data();
    }
    void Unmap() override { --_mappers; }
    bool IsMapped() const override { return _mappers.load() != 0; }
    void Resolve() override {} // written resolved
    bool IsConverged() const override { return _converged.load(); }
    void SetConverged(bool converged) { _converged.store(converged); }

    // Fills the buffer with a clear value (float, GfVec3f/4f, int...); an
    // empty value leaves it as it is.
    void Clear(const VtValue& value);
    // Writes `image` (top row first) into `window` (y-down pixels of the buffer), each image
    // pixel over `block` x `block` pixels from the window's top-left corner (a preview's block),
    // clipped to the window; channels past the image's are `fill` (alpha 1).
    void WriteImage(const dermis::Image& image, const dermis::PixelWindow& window, int block = 1,
                    float fill = 1.0f);

  private:
    void _Deallocate() override;
    void _WritePixel(size_t index, const float* values, int count, float fill);

    unsigned int _width = 0, _height = 0;
    HdFormat _format = HdFormatInvalid;
    std::vector<uint8_t> _data;
    std::atomic<int> _mappers{0};
    std::atomic<bool> _converged{false};
};

PXR_NAMESPACE_CLOSE_SCOPE
