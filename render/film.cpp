#include "film.h"

#include "core/names.h"

#include <cstdint>

namespace dermis {

namespace {
const EnumName<Aov> kAovNames[] = {
    {Aov::Color, "color"},         {Aov::Albedo, "albedo"}, {Aov::Normal, "normal"},
    {Aov::Depth, "depth"},         {Aov::PrimId, "primId"}, {Aov::InstanceId, "instanceId"},
    {Aov::ElementId, "elementId"}, {Aov::Uv, "uv"},
};
static_assert(sizeof(kAovNames) / sizeof(kAovNames[0]) == kAovCount, "every AOV has a name");
} // namespace

bool parseAov(const std::string& s, Aov* out) {
    return parseEnumName(kAovNames, s, out);
}

const char* aovName(Aov a) {
    return enumName(kAovNames, a);
}

std::string aovNameList() {
    return enumNameList(kAovNames);
}

PixelWindow tileWindow(int index, int count, int width, int height) {
    if (count <= 0 || index < 0 || index >= count || width <= 0 || height <= 0) return {};
    int columns = 1;
    for (int c = 1; int64_t(c) * c <= count; ++c)
        if (count % c == 0) columns = c;
    const int rows = count / columns;
    if (columns > width || rows > height) return {};
    const int col = index % columns, row = index / columns;
    // 64-bit products: 65536 x 65536 images in up to 2^31 tiles.
    auto cut = [](int size, int parts, int i) { return int(int64_t(size) * i / parts); };
    return {cut(width, columns, col), cut(height, rows, row), cut(width, columns, col + 1),
            cut(height, rows, row + 1)};
}

void Film::resize(int width, int height) {
    width_ = std::max(width, 0);
    height_ = std::max(height, 0);
    color_.assign(pixelCount(), RGB(0));
    albedo_.assign(pixelCount(), RGB(0));
    first_.assign(pixelCount(), PixelFirstHit());
    if (keepHitLocations_)
        locations_.assign(pixelCount(), PixelHitLocation());
    else
        std::vector<PixelHitLocation>().swap(locations_);
    samples_ = 0;
}

void Film::clear() {
    resize(width_, height_);
}

Image Film::resolve(Aov aov) const {
    Image img(width_, height_, aovChannelCount(aov));
    const float inv = samples_ > 0 ? 1.0f / samples_ : 0.0f;
    for (size_t i = 0; i < pixelCount(); ++i) {
        float* px = &img.pixels[i * img.channels];
        const PixelFirstHit& f = first_[i];
        switch (aov) {
        case Aov::Color:
        case Aov::Albedo: {
            const RGB v = (aov == Aov::Color ? color_[i] : albedo_[i]) * inv;
            for (int c = 0; c < 3; ++c)
                px[c] = v[c];
            break;
        }
        case Aov::Normal:
            for (int c = 0; c < 3; ++c)
                px[c] = f.normal[c];
            break;
        case Aov::Depth:
            px[0] = f.depth;
            break;
        case Aov::PrimId:
            px[0] = float(f.primId);
            break;
        case Aov::InstanceId:
            px[0] = float(f.instanceId);
            break;
        case Aov::ElementId:
            px[0] = float(f.elementId);
            break;
        case Aov::Uv:
            px[0] = f.uv.x;
            px[1] = f.uv.y;
            break;
        }
    }
    return img;
}

} // namespace dermis
