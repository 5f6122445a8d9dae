#include "output.h"

#include "core/text.h"

#include "shading/color.h"

#include <algorithm>
#include <filesystem>

namespace dermis {

bool isDisplayFormat(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".tif" || ext == ".tiff" ||
           ext == ".bmp";
}

Image toDisplayImage(const Image& linear) {
    Image out;
    const std::string err = ColorManager::instance().toDisplay(linear, out);
    (void)err; // toDisplay falls back to the sRGB curve itself
    return out;
}

Image composeSheet(const std::vector<Image>& input, const std::vector<std::string>& labels,
                   const std::vector<std::string>& caption, int columns) {
    constexpr int kGap = 12, kLabel = 1; // pixels between cells; label text scale
    // Small images are shown larger (nearest neighbour, by a whole factor), to be seen.
    std::vector<Image> images;
    for (const Image& im : input) {
        const int f = im.empty() ? 1 : std::max(1, 192 / std::max(im.width, im.height));
        Image big(im.width * f, im.height * f, 3);
        for (int y = 0; y < big.height; ++y)
            for (int x = 0; x < big.width; ++x)
                big.setRgb(x, y, im.rgb(x / f, y / f));
        images.push_back(std::move(big));
    }
    const int n = int(images.size());
    const int cols = columns > 0 ? columns : std::max(1, n);
    const int rows = (n + cols - 1) / cols;
    int cellW = 0, cellH = 0;
    for (const Image& im : images) {
        cellW = std::max(cellW, im.width);
        cellH = std::max(cellH, im.height);
    }
    for (const std::string& l : labels)
        cellW = std::max(cellW, textWidth(l, kLabel));
    const int labelH = textHeight(kLabel) + 8;
    int width = kGap + cols * (cellW + kGap);
    for (const std::string& c : caption)
        width = std::max(width, textWidth(c, 1) + 2 * kGap);
    const int height =
        kGap + rows * (cellH + labelH + kGap) + int(caption.size()) * (textHeight(1) + 4) + kGap;
    Image sheet(width, height, 3, 1.0f);
    for (int i = 0; i < n; ++i) {
        const int x0 = kGap + (i % cols) * (cellW + kGap),
                  y0 = kGap + (i / cols) * (cellH + labelH + kGap);
        const Image& im = images[i];
        for (int y = 0; y < im.height; ++y)
            for (int x = 0; x < im.width; ++x)
                sheet.setRgb(x0 + x, y0 + y, im.rgb(x, y));
        if (size_t(i) < labels.size())
            drawText(sheet, x0, y0 + cellH + 4, labels[i], RGB(0), kLabel);
    }
    int y = kGap + rows * (cellH + labelH + kGap);
    for (const std::string& c : caption) {
        drawText(sheet, kGap, y, c, RGB(0.2f), 1);
        y += textHeight(1) + 4;
    }
    return sheet;
}

std::string writeAov(const Film& film, Aov aov, const std::string& path) {
    return writeAovImage(film.resolve(aov), aov, path);
}

Image aovFromHydraBuffer(const Image& buffer, Aov aov) {
    const int n = aovChannelCount(aov);
    Image img(buffer.width, buffer.height, n);
    for (size_t i = 0; i < size_t(img.width) * img.height; ++i)
        for (int c = 0; c < n; ++c) {
            const float v = c < buffer.channels ? buffer.pixels[i * buffer.channels + c] : 0.0f;
            img.pixels[i * n + c] = aov == Aov::Depth && v >= 1.0f ? kInfinity : v;
        }
    return img;
}

std::string writeHydraBuffer(const Image& buffer, Aov aov, const std::string& path) {
    if (!isDisplayFormat(path)) return writeImageAtomic(path, buffer, 32);
    return writeAovImage(aovFromHydraBuffer(buffer, aov), aov, path);
}

std::string writeAovImage(Image img, Aov aov, const std::string& path) {
    if (!isDisplayFormat(path)) {
        if (aov == Aov::Depth)
            for (float& v : img.pixels)
                if (!std::isfinite(v)) v = 0; // EXR readers choke less on 0 than on inf
        return writeImageAtomic(path, img, 32);
    }
    Image disp;
    switch (aov) {
    case Aov::Color:
    case Aov::Albedo:
        disp = toDisplayImage(img);
        break;
    case Aov::Normal:
        disp = img;
        for (float& v : disp.pixels)
            v = clamp01(0.5f * v + 0.5f);
        break;
    case Aov::Uv: // u red, v green, the fractional part (repeating textures)
        disp = Image(img.width, img.height, 3);
        for (size_t i = 0; i < size_t(img.width) * img.height; ++i)
            for (int c = 0; c < 2; ++c) {
                const float v = img.pixels[i * 2 + c];
                disp.pixels[i * 3 + c] = std::isfinite(v) ? v - std::floor(v) : 0;
            }
        break;
    case Aov::Depth: {
        float lo = kInfinity, hi = 0;
        for (float v : img.pixels)
            if (std::isfinite(v)) {
                lo = std::min(lo, v);
                hi = std::max(hi, v);
            }
        disp = img;
        for (float& v : disp.pixels)
            v = std::isfinite(v) && hi > lo ? 1 - (v - lo) / (hi - lo) : 0;
        break;
    }
    default: {
        // Ids: a stable pseudo-colour per id.
        disp = Image(img.width, img.height, 3);
        for (size_t i = 0; i < size_t(img.width) * img.height; ++i) {
            const int id = int(img.pixels[i]);
            uint32_t h = uint32_t(id + 1) * 2654435761u;
            for (int c = 0; c < 3; ++c)
                disp.pixels[i * 3 + c] = id < 0 ? 0 : ((h >> (8 * c)) & 255) / 255.0f;
        }
    }
    }
    return writeImageAtomic(path, disp, 8);
}

} // namespace dermis
