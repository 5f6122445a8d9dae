#include "renderBuffer.h"

#include "convert.h"
#include "renderParam.h"

#include "pxr/base/gf/half.h"
#include "pxr/base/tf/diagnostic.h"

#include <algorithm>
#include <cmath>
#include <cstring>

PXR_NAMESPACE_OPEN_SCOPE

void HdDermisRenderBuffer::Sync(HdSceneDelegate* sceneDelegate, HdRenderParam* renderParam,
                                HdDirtyBits* dirtyBits) {
    if (*dirtyBits & DirtyDescription) {
        // The render thread may be writing into this buffer: stop it first.
        auto* param = static_cast<HdDermisRenderParam*>(renderParam);
        param->StopRender();
        param->RequestRestart();
    }
    HdRenderBuffer::Sync(sceneDelegate, renderParam, dirtyBits);
}

void HdDermisRenderBuffer::Finalize(HdRenderParam* renderParam) {
    auto* param = static_cast<HdDermisRenderParam*>(renderParam);
    param->StopRender();
    param->RequestRestart();
    HdRenderBuffer::Finalize(renderParam);
}

bool HdDermisRenderBuffer::Allocate(GfVec3i const& dimensions, HdFormat format, bool) {
    _Deallocate();
    if (dimensions[2] != 1) {
        TF_WARN("Dermis: render buffer '%s' is %dx%dx%d; only 2D buffers (depth 1) are supported",
                GetId().GetText(), dimensions[0], dimensions[1], dimensions[2]);
        return false;
    }
    if (dimensions[0] < 0 || dimensions[1] < 0 || format == HdFormatInvalid) return false;
    if (format == HdFormatFloat32UInt8) {
        TF_WARN("Dermis: render buffer '%s': format Float32UInt8 is not supported",
                GetId().GetText());
        return false;
    }
    _width = unsigned(dimensions[0]);
    _height = unsigned(dimensions[1]);
    _format = format;
    _data.assign(size_t(_width) * _height * HdDataSizeOfFormat(format), 0);
    _converged = false;
    return true;
}

void HdDermisRenderBuffer::_Deallocate() {
    _width = _height = 0;
    _format = HdFormatInvalid;
    _data.clear();
    _data.shrink_to_fit();
    _converged = false;
}

void HdDermisRenderBuffer::_WritePixel(size_t index, const float* values, int count, float fill) {
    const HdFormat component = HdGetComponentFormat(_format);
    const int n = int(HdGetComponentCount(_format));
    uint8_t* px = _data.data() + index * HdDataSizeOfFormat(_format);
    for (int c = 0; c < n; ++c) {
        float v = c < count ? values[c] : (c == 3 ? fill : 0.0f);
        if (!std::isfinite(v)) v = 0; // never hand NaN to a viewer
        switch (component) {
        case HdFormatUNorm8:
            px[c] = uint8_t(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f));
            break;
        case HdFormatSNorm8:
            reinterpret_cast<int8_t*>(px)[c] =
                int8_t(std::lround(std::clamp(v, -1.0f, 1.0f) * 127.0f));
            break;
        case HdFormatFloat16:
            reinterpret_cast<GfHalf*>(px)[c] = GfHalf(v);
            break;
        case HdFormatFloat32:
            reinterpret_cast<float*>(px)[c] = v;
            break;
        case HdFormatInt16:
            reinterpret_cast<int16_t*>(px)[c] =
                int16_t(std::clamp(std::lround(v), -32768l, 32767l));
            break;
        case HdFormatUInt16:
            reinterpret_cast<uint16_t*>(px)[c] = uint16_t(std::clamp(std::lround(v), 0l, 65535l));
            break;
        case HdFormatInt32:
            reinterpret_cast<int32_t*>(px)[c] = int32_t(std::lround(v));
            break;
        default:
            break;
        }
    }
}

void HdDermisRenderBuffer::Clear(const VtValue& value) {
    if (value.IsEmpty() || _data.empty()) return;
    const dermis::hydra::PrimvarInput v = HdDermis::ToPrimvar(value, HdInterpolationConstant);
    if (v.components == 0 || v.values.empty()) return;
    const size_t n = size_t(_width) * _height;
    for (size_t i = 0; i < n; ++i)
        _WritePixel(i, v.values.data(), v.components, 1.0f);
}

void HdDermisRenderBuffer::WriteImage(const dermis::Image& image, const dermis::PixelWindow& window,
                                      int block, float fill) {
    if (_data.empty()) return;
    block = std::max(block, 1);
    const size_t pixelBytes = HdDataSizeOfFormat(_format);
    const int x1 = std::min(window.x1, int(_width)), y1 = std::min(window.y1, int(_height));
    for (int y = 0; y < image.height; ++y) {
        const int top = window.y0 + y * block;
        for (int x = 0; x < image.width; ++x) {
            const int left = window.x0 + x * block;
            // The block's first pixel in the buffer is converted, the others are its copies.
            const uint8_t* first = nullptr;
            for (int by = std::max(top, 0); by < std::min(top + block, y1); ++by) {
                const size_t row = size_t(_height - 1 - unsigned(by)); // y down -> bottom-up rows
                for (int bx = std::max(left, 0); bx < std::min(left + block, x1); ++bx) {
                    const size_t i = row * _width + size_t(bx);
                    if (first) {
                        std::memcpy(_data.data() + i * pixelBytes, first, pixelBytes);
                    } else {
                        _WritePixel(i, image.at(x, y), image.channels, fill);
                        first = _data.data() + i * pixelBytes;
                    }
                }
            }
        }
    }
}

PXR_NAMESPACE_CLOSE_SCOPE
