#include "color.h"

#include "core/log.h"

#include <OpenColorIO/OpenColorIO.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>

#ifndef DERMIS_OCIO_DEFAULT_CONFIG
#define DERMIS_OCIO_DEFAULT_CONFIG ""
#endif
#ifndef DERMIS_OCIO_INSTALLED_CONFIG
#define DERMIS_OCIO_INSTALLED_CONFIG ""
#endif

namespace OCIO = OCIO_NAMESPACE;

namespace dermis {

struct ColorManager::Impl {
    OCIO::ConstConfigRcPtr config;
    std::string path;
};

namespace {
OCIO::ConstConfigRcPtr tryLoad(const std::string& path, std::string* why) {
    if (path.empty()) return nullptr;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        *why = "'" + path + "' not found";
        return nullptr;
    }
    try {
        auto cfg = OCIO::Config::CreateFromFile(path.c_str());
        cfg->validate();
        return cfg;
    } catch (const std::exception& e) {
        *why = "'" + path + "': " + e.what();
        return nullptr;
    }
}
} // namespace

ColorManager::ColorManager() : impl_(new Impl) {
    // Order: $OCIO (the user's choice), $DERMIS_OCIO_CONFIG, the installed copy, the source tree.
    std::string why;
    const char* envOcio = std::getenv("OCIO");
    if (envOcio && *envOcio) {
        impl_->config = tryLoad(envOcio, &why);
        if (impl_->config)
            impl_->path = envOcio;
        else
            logWarning("$OCIO config " + why + "; using Dermis's own config");
    }
    const char* envOwn = std::getenv("DERMIS_OCIO_CONFIG");
    for (const std::string& candidate :
         {std::string(envOwn ? envOwn : ""), std::string(DERMIS_OCIO_INSTALLED_CONFIG),
          std::string(DERMIS_OCIO_DEFAULT_CONFIG)}) {
        if (impl_->config) break;
        impl_->config = tryLoad(candidate, &why);
        if (impl_->config) impl_->path = candidate;
    }
    if (!impl_->config)
        logWarning("no OpenColorIO config could be loaded; only sRGB, linear and raw conversions "
                   "are available");
}

ColorManager& ColorManager::instance() {
    static ColorManager manager;
    return manager;
}

const std::string& ColorManager::configPath() const {
    return impl_->path;
}

std::string ColorManager::canonicalName(const std::string& cs) const {
    if (!impl_->config) return {};
    auto space = impl_->config->getColorSpace(cs.c_str());
    return space ? space->getName() : std::string();
}

bool ColorManager::isData(const std::string& cs) const {
    if (!impl_->config) return cs == "raw" || cs == "Raw" || cs == "data";
    auto space = impl_->config->getColorSpace(cs.c_str());
    return space && space->isData();
}

bool ColorManager::isSceneLinear(const std::string& cs) const {
    if (!impl_->config) return cs == "linear" || cs == "lin_rec709";
    const std::string name = canonicalName(cs);
    const std::string linear = canonicalName(OCIO::ROLE_SCENE_LINEAR);
    return !name.empty() && name == linear;
}

std::string ColorManager::toSceneLinear(Image& image, const std::string& cs) const {
    if (image.empty() || isData(cs) || isSceneLinear(cs)) return {};
    const int nc = std::min(image.channels, 3);
    if (!impl_->config) {
        if (cs == "sRGB" || cs == "srgb_texture") {
            for (size_t i = 0; i < image.pixels.size(); i += image.channels)
                for (int c = 0; c < nc; ++c)
                    image.pixels[i + c] = srgbToLinear(image.pixels[i + c]);
            return {};
        }
        return "colour space '" + cs + "' unknown without an OpenColorIO config";
    }
    try {
        auto proc = impl_->config->getProcessor(cs.c_str(), OCIO::ROLE_SCENE_LINEAR);
        auto cpu = proc->getDefaultCPUProcessor();
        if (image.channels == 3 || image.channels == 4) {
            OCIO::PackedImageDesc desc(image.pixels.data(), image.width, image.height,
                                       image.channels);
            cpu->apply(desc);
        } else {
            for (size_t i = 0; i < image.pixels.size(); i += image.channels) {
                float px[3] = {image.pixels[i], image.pixels[i], image.pixels[i]};
                cpu->applyRGB(px);
                for (int c = 0; c < image.channels && c < 3; ++c)
                    image.pixels[i + c] = px[c];
            }
        }
    } catch (const std::exception& e) {
        return "colour space '" + cs + "': " + e.what();
    }
    return {};
}

std::string ColorManager::toDisplay(const Image& linear, Image& out, const std::string& display,
                                    const std::string& view) const {
    out = linear;
    if (!impl_->config) {
        for (size_t i = 0; i < out.pixels.size(); i += out.channels)
            for (int c = 0; c < std::min(out.channels, 3); ++c)
                out.pixels[i + c] = linearToSrgb(clamp01(out.pixels[i + c]));
        return {};
    }
    try {
        const std::string disp = display.empty() ? impl_->config->getDefaultDisplay() : display;
        const std::string v = view.empty() ? impl_->config->getDefaultView(disp.c_str()) : view;
        auto transform = OCIO::DisplayViewTransform::Create();
        transform->setSrc(OCIO::ROLE_SCENE_LINEAR);
        transform->setDisplay(disp.c_str());
        transform->setView(v.c_str());
        auto cpu = impl_->config->getProcessor(transform)->getDefaultCPUProcessor();
        if (out.channels == 3 || out.channels == 4) {
            OCIO::PackedImageDesc desc(out.pixels.data(), out.width, out.height, out.channels);
            cpu->apply(desc);
        } else {
            for (size_t i = 0; i < out.pixels.size(); i += out.channels) {
                float px[3] = {out.pixels[i], out.pixels[i], out.pixels[i]};
                cpu->applyRGB(px);
                out.pixels[i] = px[0];
            }
        }
        for (float& p : out.pixels)
            p = std::isfinite(p) ? clamp01(p) : 0.0f;
    } catch (const std::exception& e) {
        return std::string("display transform: ") + e.what();
    }
    return {};
}

float srgbToLinear(float v) {
    return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f);
}
float linearToSrgb(float v) {
    return v <= 0.0031308f ? v * 12.92f : 1.055f * std::pow(v, 1.0f / 2.4f) - 0.055f;
}

RGB blackbodyColor(float kelvin) {
    const float t = std::clamp(kelvin, 1000.0f, 40000.0f);
    // Integrate Planck's law against the CIE 1931 observer (Wyman et al. 2013 fit).
    auto g = [](float x, float mu, float s1, float s2) {
        const float s = x < mu ? s1 : s2;
        return std::exp(-0.5f * sqr((x - mu) / s));
    };
    double X = 0, Y = 0, Z = 0;
    for (float lambda = 380.0f; lambda <= 780.0f; lambda += 5.0f) {
        const double l = lambda * 1e-9;
        const double planck = 1.0 / (std::pow(l, 5.0) * (std::exp(1.4387769e-2 / (l * t)) - 1.0));
        const float xb = 1.056f * g(lambda, 599.8f, 37.9f, 31.0f) +
                         0.362f * g(lambda, 442.0f, 16.0f, 26.7f) -
                         0.065f * g(lambda, 501.1f, 20.4f, 26.2f);
        const float yb =
            0.821f * g(lambda, 568.8f, 46.9f, 40.5f) + 0.286f * g(lambda, 530.9f, 16.3f, 31.1f);
        const float zb =
            1.217f * g(lambda, 437.0f, 11.8f, 36.0f) + 0.681f * g(lambda, 459.0f, 26.0f, 13.8f);
        X += planck * xb;
        Y += planck * yb;
        Z += planck * zb;
    }
    if (!(Y > 0)) return RGB(1);
    const float x = float(X / Y), z = float(Z / Y);
    RGB c(3.2404542f * x - 1.5371385f - 0.4985314f * z,
          -0.9692660f * x + 1.8760108f + 0.0415560f * z,
          0.0556434f * x - 0.2040259f + 1.0572252f * z);
    c = glm::max(c, RGB(0));
    const float lum = luminance(c);
    return lum > 0 ? c / lum : RGB(1);
}

} // namespace dermis
