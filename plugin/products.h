// Render products (UsdRender's RenderProduct, Hydra's renderSettings Bprim) as both of their
// renderers make them: dermis-hdrender --settings, which binds the products' vars as a host, and
// the delegate's own pass when the active settings prim drives it (renderPass.h). What a product
// asks (its framing, its vars' AOVs) and how its file is written are defined once, here.
#pragma once

#include "core/image.h"
#include "render/film.h"

#include "pxr/base/gf/range2f.h"
#include "pxr/imaging/cameraUtil/conformWindow.h"
#include "pxr/imaging/hd/renderBuffer.h"
#include "pxr/pxr.h"

#include <string>
#include <vector>

PXR_NAMESPACE_OPEN_SCOPE

// A product's conform policy (UsdRender's and Hydra's token) as Hydra's camera framing applies
// it; expandAperture, the fallback, for anything else.
CameraUtilConformWindowPolicy HdDermisConformPolicy(const TfToken& policy);

// A product's data window (NDC, y up) as pixels of its width x height image (y down), clamped
// to the image (dermis::hydra::productPixels); empty when it holds no pixel.
dermis::PixelWindow HdDermisProductPixels(const GfRange2f& ndc, int width, int height);

// The AOV a render var names: its source name, "primvars:"-prefixed for a primvar source;
// empty for a light path expression (Dermis has none).
std::string HdDermisRenderVarAov(const std::string& sourceName, const TfToken& sourceType);

// The engine's AOV of a Hydra AOV name (primvars:st is the uv AOV), for writers that treat AOVs
// by kind; false for a name the engine has no AOV for.
bool HdDermisEngineAov(const std::string& name, dermis::Aov* aov);

// A render buffer's contents as a top-row-first float image.
dermis::Image HdDermisReadBuffer(HdRenderBuffer* buffer);

// Writes an AOV's image: EXR as the buffer holds it; PNG and other display formats through the
// engine's own AOV writer (display transform, id colours). "" or an error.
std::string HdDermisWriteAov(const dermis::Image& image, const std::string& aov,
                             const std::string& path);

// One var of a product as rendered: the whole frame's image of its AOV.
struct HdDermisProductLayer {
    std::string var; // the render var's name (its prim's)
    std::string aov;
    dermis::Image image;
};

// A product's file: an EXR with a layer per var, of the data window's pixels placed in the
// whole frame (the first colour var's channels are R, G, B, A, the others VAR.R... or VAR), or
// a display image of its first var (a warning when it drops others). "" or an error.
std::string HdDermisWriteProduct(const std::string& file,
                                 const std::vector<HdDermisProductLayer>& layers,
                                 const dermis::PixelWindow& window);

PXR_NAMESPACE_CLOSE_SCOPE
