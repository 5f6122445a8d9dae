#include "products.h"

#include "plugin/translate.h"
#include "render/output.h"

#include "pxr/base/tf/diagnostic.h"
#include "pxr/base/tf/stringUtils.h"
#include "pxr/imaging/hd/tokens.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

PXR_NAMESPACE_OPEN_SCOPE

CameraUtilConformWindowPolicy HdDermisConformPolicy(const TfToken& policy) {
    const auto& t = HdAspectRatioConformPolicyTokens;
    if (policy == t->adjustApertureWidth) return CameraUtilMatchVertically;
    if (policy == t->adjustApertureHeight) return CameraUtilMatchHorizontally;
    if (policy == t->cropAperture) return CameraUtilCrop;
    if (policy == t->adjustPixelAspectRatio) return CameraUtilDontConform;
    return CameraUtilFit; // expandAperture, UsdRender's fallback
}

dermis::PixelWindow HdDermisProductPixels(const GfRange2f& ndc, int width, int height) {
    return dermis::hydra::productPixels(ndc.GetMin()[0], ndc.GetMin()[1], ndc.GetMax()[0],
                                        ndc.GetMax()[1], width, height);
}

std::string HdDermisRenderVarAov(const std::string& sourceName, const TfToken& sourceType) {
    static const TfToken primvar("primvar"), lpe("lpe");
    if (sourceType == lpe) return {};
    if (sourceType == primvar && !TfStringStartsWith(sourceName, "primvars:"))
        return HdAovTokensMakePrimvar(TfToken(sourceName)).GetString();
    return sourceName;
}

dermis::Image HdDermisReadBuffer(HdRenderBuffer* rb) {
    rb->Resolve();
    const int w = int(rb->GetWidth()), h = int(rb->GetHeight());
    const HdFormat f = rb->GetFormat();
    const int n = int(HdGetComponentCount(f));
    const HdFormat c = HdGetComponentFormat(f);
    dermis::Image img(w, h, n);
    const uint8_t* data = static_cast<const uint8_t*>(rb->Map());
    const size_t pixelSize = HdDataSizeOfFormat(f);
    for (int y = 0; y < h && data; ++y)
        for (int x = 0; x < w; ++x) {
            const uint8_t* px =
                data + (size_t(h - 1 - y) * w + x) * pixelSize; // row 0 is the bottom
            for (int k = 0; k < n; ++k) {
                float v = 0;
                switch (c) {
                case HdFormatUNorm8:
                    v = px[k] / 255.0f;
                    break;
                case HdFormatSNorm8:
                    v = std::max(reinterpret_cast<const int8_t*>(px)[k] / 127.0f, -1.0f);
                    break;
                case HdFormatFloat16:
                    v = float(reinterpret_cast<const GfHalf*>(px)[k]);
                    break;
                case HdFormatFloat32:
                    v = reinterpret_cast<const float*>(px)[k];
                    break;
                case HdFormatInt16:
                    v = reinterpret_cast<const int16_t*>(px)[k];
                    break;
                case HdFormatUInt16:
                    v = reinterpret_cast<const uint16_t*>(px)[k];
                    break;
                case HdFormatInt32:
                    v = float(reinterpret_cast<const int32_t*>(px)[k]);
                    break;
                default:
                    break;
                }
                img.at(x, y)[k] = v;
            }
        }
    rb->Unmap();
    return img;
}

bool HdDermisEngineAov(const std::string& name, dermis::Aov* aov) {
    if (name == HdAovTokensMakePrimvar(TfToken("st")).GetString()) {
        *aov = dermis::Aov::Uv;
        return true;
    }
    return dermis::parseAov(name, aov);
}

std::string HdDermisWriteAov(const dermis::Image& img, const std::string& aovName,
                             const std::string& path) {
    dermis::Aov aov;
    if (!HdDermisEngineAov(aovName, &aov)) return dermis::writeImageAtomic(path, img, 32);
    return dermis::writeHydraBuffer(img, aov, path);
}

std::string HdDermisWriteProduct(const std::string& file,
                                 const std::vector<HdDermisProductLayer>& layers,
                                 const dermis::PixelWindow& window) {
    if (layers.empty()) return "render product '" + file + "' has no layer";
    std::vector<dermis::Image> parts;
    for (const HdDermisProductLayer& layer : layers) {
        const dermis::Image& all = layer.image;
        dermis::Image part(window.width(), window.height(), all.channels);
        for (int y = 0; y < part.height; ++y)
            std::copy_n(all.at(window.x0, window.y0 + y), size_t(part.width) * all.channels,
                        part.at(0, y));
        parts.push_back(std::move(part));
    }
    if (std::filesystem::path(file).extension() != ".exr") {
        if (layers.size() > 1)
            TF_WARN("Dermis: %s holds one image: only render var '%s' is written (an .exr "
                    "product holds them all)",
                    file.c_str(), layers[0].var.c_str());
        return HdDermisWriteAov(parts[0], layers[0].aov, file);
    }
    std::vector<const dermis::Image*> images;
    std::vector<std::string> names;
    bool beauty = false;
    for (size_t i = 0; i < parts.size(); ++i) {
        images.push_back(&parts[i]);
        // The first colour var is the image itself: R, G, B, A, as viewers expect.
        const bool plain = !beauty && layers[i].aov == HdAovTokens->color.GetString();
        beauty = beauty || plain;
        for (int c = 0; c < parts[i].channels; ++c)
            names.push_back(plain                    ? std::string(1, "RGBA"[c])
                            : parts[i].channels == 1 ? layers[i].var
                                                     : layers[i].var + "." + "RGBA"[c]);
    }
    dermis::ExrHeader header;
    header.x = window.x0;
    header.y = window.y0;
    header.fullWidth = layers[0].image.width;
    header.fullHeight = layers[0].image.height;
    return dermis::writeLayeredExr(file, images, names, header);
}

PXR_NAMESPACE_CLOSE_SCOPE
