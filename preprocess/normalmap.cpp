#include "normalmap.h"

#include "shading/color.h"

#include <cmath>

namespace dermis {

Image sanitizeNormals(const Image& raw) {
    Image out(raw.width, raw.height, 3);
    if (raw.channels < 3) return out;
    for (int y = 0; y < raw.height; ++y)
        for (int x = 0; x < raw.width; ++x) {
            const Vec3 v = raw.rgb(x, y);
            const float len2 = glm::dot(v, v);
            // 0.1 rejects the (0.5,0.5,0.5) "no data" texels of encoded maps after quantisation.
            out.setRgb(x, y, std::isfinite(len2) && len2 > 0.01f ? v / std::sqrt(len2) : Vec3(0));
        }
    return out;
}

double meanAngleDeg(const Image& a, const Image& b, const std::vector<uint8_t>* mask) {
    if (a.width != b.width || a.height != b.height) return 0.0;
    double sum = 0.0;
    size_t count = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            if (mask && !(*mask)[size_t(y) * a.width + x]) continue;
            const Vec3 na = a.rgb(x, y), nb = b.rgb(x, y);
            if (!isValidNormal(na) || !isValidNormal(nb)) continue;
            sum += angleDeg(na, nb);
            ++count;
        }
    return count ? sum / double(count) : 0.0;
}

Image toTangentSpace(const Image& normals, const Image& frameNormals, const Image& frameTangents) {
    Image out(normals.width, normals.height, 3);
    const bool sizesMatch =
        frameNormals.width == normals.width && frameNormals.height == normals.height &&
        frameTangents.width == normals.width && frameTangents.height == normals.height &&
        normals.channels >= 3 && frameNormals.channels >= 3 && frameTangents.channels >= 3;
    for (int y = 0; y < out.height; ++y)
        for (int x = 0; x < out.width; ++x) {
            Vec3 local = defaultNormal();
            if (sizesMatch) {
                const Vec3 n = safeNormalize(frameNormals.rgb(x, y), Vec3(0));
                const Vec3 t0 = frameTangents.rgb(x, y);
                const Vec3 t = safeNormalize(t0 - n * glm::dot(n, t0), Vec3(0));
                const Vec3 v = safeNormalize(normals.rgb(x, y), Vec3(0));
                const float sign =
                    frameTangents.channels >= 4 && frameTangents.at(x, y)[3] < 0 ? -1.0f : 1.0f;
                if (isValidNormal(n) && isValidNormal(t) && isValidNormal(v))
                    local = safeNormalize(Frame(t, sign * glm::cross(n, t), n).toLocal(v),
                                          defaultNormal());
            }
            out.setRgb(x, y, local);
        }
    return out;
}

std::vector<uint8_t> chartMask(const ChartMap* charts, int width, int height) {
    std::vector<uint8_t> mask(size_t(width) * size_t(height), 1);
    if (charts && !charts->empty())
        for (size_t i = 0; i < mask.size() && i < charts->ids.size(); ++i)
            mask[i] = charts->ids[i] >= 0;
    return mask;
}

std::string loadNormalMap(const std::string& path, Image& out) {
    Image img;
    const ImageReadResult r = readImage(path, img);
    if (!r.ok) return r.error;
    if (img.channels < 3)
        return "normal map '" + path + "': " + std::to_string(img.channels) +
               " channel(s), need at least 3 (x, y, z)";
    if (!r.isFloat)
        for (size_t i = 0; i < img.pixels.size(); i += img.channels)
            for (int c = 0; c < 3; ++c)
                img.pixels[i + c] = 2.0f * img.pixels[i + c] - 1.0f;
    out = Image(img.width, img.height, 3);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            out.setRgb(x, y, img.rgb(x, y));
    return {};
}

std::string loadChartMap(const std::string& path, ChartMap& out) {
    Image img;
    const ImageReadResult r = readImage(path, img);
    if (!r.ok) return r.error;
    out.width = img.width;
    out.height = img.height;
    out.ids.assign(size_t(img.width) * img.height, -1);
    const double scale = r.isFloat ? 1.0 : std::ldexp(1.0, r.bitsPerChannel) - 1.0;
    for (size_t i = 0; i < out.ids.size(); ++i) {
        const double v = double(img.pixels[i * img.channels]) * scale;
        if (!std::isfinite(v) || std::abs(v) > 2.0e9) continue; // stays empty
        const int id = int(std::lround(v));
        out.ids[i] = r.isFloat ? (v < 0 ? -1 : id) : (id == 0 ? -1 : id);
    }
    return {};
}

std::string writeNormalMap(const std::string& path, const Image& normals, bool png16) {
    if (!png16) return writeImageAtomic(path, normals, 32);
    Image enc = normals;
    for (float& v : enc.pixels)
        v = clamp01(0.5f * v + 0.5f);
    return writeImageAtomic(path, enc, 16);
}

std::string writeColorMap(const std::string& path, const Image& linear, bool png16) {
    if (!png16) return writeImageAtomic(path, linear, 32);
    Image enc = linear;
    for (float& v : enc.pixels)
        v = linearToSrgb(clamp01(v));
    return writeImageAtomic(path, enc, 16);
}

} // namespace dermis
