#include "tile_file.h"

#include "core/image.h"
#include "shading/material.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

namespace dermis {

namespace {

constexpr uint64_t kFnvOffset = 1469598103934665603ull, kFnvPrime = 1099511628211ull;

uint64_t fnv1a(uint64_t h, const char* data, size_t n) {
    for (size_t i = 0; i < n; ++i)
        h = (h ^ uint8_t(data[i])) * kFnvPrime;
    return h;
}

// "color.R" for channel 0 of colour, "depth" for the one channel of depth.
std::string channelName(Aov a, int channel, int count) {
    if (count == 1) return aovName(a);
    return std::string(aovName(a)) + "." + "RGBA"[channel];
}

int channelsOf(const TileHeader& h, size_t i) {
    return i < h.channels.size() ? h.channels[i] : aovChannelCount(h.aovs[i]);
}

std::string aovList(const std::vector<Aov>& aovs) {
    std::string s;
    for (Aov a : aovs)
        s += (s.empty() ? "" : ",") + std::string(aovName(a));
    return s;
}

std::string windowText(const PixelWindow& w) {
    return "[" + std::to_string(w.x0) + ", " + std::to_string(w.x1) + ") x [" +
           std::to_string(w.y0) + ", " + std::to_string(w.y1) + ")";
}

// The first line where two job texts differ, for a refusal's message.
std::string firstDifference(const std::string& a, const std::string& b) {
    std::istringstream sa(a), sb(b);
    std::string la, lb;
    while (true) {
        const bool ga = bool(std::getline(sa, la)), gb = bool(std::getline(sb, lb));
        if (!ga && !gb) return "the scene's files differ";
        if (!ga || !gb || la != lb)
            return "'" + (ga ? la : "(nothing)") + "' against '" + (gb ? lb : "(nothing)") + "'";
    }
}

} // namespace

std::string jobKey(const std::vector<std::string>& files, const std::string& text,
                   std::string* error) {
    uint64_t h = kFnvOffset;
    std::vector<char> buf(1 << 16);
    for (const std::string& f : files) {
        std::ifstream in(f, std::ios::binary);
        if (!in) {
            *error = "file '" + f + "': cannot be read";
            return {};
        }
        while (in) {
            in.read(buf.data(), std::streamsize(buf.size()));
            h = fnv1a(h, buf.data(), size_t(in.gcount()));
        }
        h = fnv1a(h, "\0", 1); // files "ab" + "c" and "a" + "bc" differ
    }
    h = fnv1a(h, text.data(), text.size());
    char hex[17];
    std::snprintf(hex, sizeof hex, "%016" PRIx64, h);
    return hex;
}

std::string describeSettings(const RenderSettings& s) {
    std::ostringstream o;
    o.precision(9);
    const DipoleSettings& d = s.dipole;
    const DipoleSettings& c = s.hybrid.cache;
    o << "size=" << s.width << "x" << s.height << "\nspp=" << s.samplesPerPixel
      << "\nmaxDepth=" << s.maxDepth << "\nseed=" << s.seed
      << "\nmode=" << (s.shading.mode ? shadingModeName(*s.shading.mode) : "material")
      << "\nnormalMap=" << normalMapChoiceName(s.shading.normalMapChoice);
    for (const auto& [name, x] :
         {std::pair<const char*, const DipoleSettings*>{"dipole", &d}, {"hybrid.cache", &c}})
        o << "\n"
          << name << "=" << x->sampleSpacingMm << " mm, " << x->maxSamples << " samples, "
          << x->irradianceRays << " rays, " << x->bounceRays << " bounce rays, " << x->maxSolidAngle
          << " sr, focus " << x->focusRadiusMm << " mm x" << x->farSpacingFactor
          << (x->indirect ? ", indirect" : ", direct only");
    o << "\nhybrid.nearRadius=" << s.hybrid.nearRadiusMm << " mm\n";
    return o.str();
}

std::string writeTile(const Film& film, const TileHeader& header, const std::string& path) {
    std::vector<Image> images;
    for (Aov a : header.aovs)
        images.push_back(film.resolve(a));
    return writeTile(images, header, path);
}

std::string writeTile(const std::vector<Image>& images, const TileHeader& header,
                      const std::string& path) {
    const int w = header.window.width(), h = header.window.height();
    if (header.window.empty() || header.aovs.empty())
        return "tile '" + path + "': nothing to write";
    std::vector<std::string> names;
    std::string channelCounts;
    for (size_t i = 0; i < header.aovs.size(); ++i) {
        const Aov a = header.aovs[i];
        const int count = channelsOf(header, i);
        if (i >= images.size() || images[i].width != w || images[i].height != h ||
            images[i].channels != count || count < 1 || count > 4)
            return "tile '" + path + "': AOV " + aovName(a) + " is not a " + std::to_string(w) +
                   "x" + std::to_string(h) + " image of " + std::to_string(count) + " channel(s)";
        for (int c = 0; c < count; ++c)
            names.push_back(channelName(a, c, count));
        channelCounts += (i ? "," : "") + std::to_string(count);
    }
    ExrHeader exr;
    exr.x = header.window.x0;
    exr.y = header.window.y0;
    exr.fullWidth = header.imageWidth;
    exr.fullHeight = header.imageHeight;
    exr.ints = {{"dermis:tileIndex", header.tileIndex},
                {"dermis:tileCount", header.tileCount},
                {"dermis:samplesPerPixel", header.samplesPerPixel}};
    exr.strings = {{"dermis:seed", std::to_string(header.seed)},
                   {"dermis:jobKey", header.jobKey},
                   {"dermis:jobText", header.jobText},
                   {"dermis:aovs", aovList(header.aovs)},
                   {"dermis:channels", channelCounts},
                   {"dermis:source", header.fromHydra ? "hydra" : "engine"}};
    std::vector<const Image*> layers;
    for (const Image& img : images)
        layers.push_back(&img);
    layers.resize(header.aovs.size());
    if (const std::string err = writeLayeredExr(path, layers, names, exr); !err.empty())
        return "tile " + err.substr(err.find('\''));
    return {};
}

std::string readTile(const std::string& path, TileHeader* header, std::vector<Image>* images) {
    if (std::string err = checkImageFile(path); !err.empty()) return err;
    auto in = OIIO::ImageInput::open(path);
    if (!in) return "tile '" + path + "': cannot be read (" + OIIO::geterror() + ")";
    const OIIO::ImageSpec& spec = in->spec();
    TileHeader h;
    h.jobKey = spec.get_string_attribute("dermis:jobKey");
    if (h.jobKey.empty()) return "tile '" + path + "': not a Dermis tile (no dermis:jobKey)";
    h.jobText = spec.get_string_attribute("dermis:jobText");
    h.imageWidth = spec.full_width;
    h.imageHeight = spec.full_height;
    h.window = {spec.x, spec.y, spec.x + spec.width, spec.y + spec.height};
    h.fromHydra = spec.get_string_attribute("dermis:source") == "hydra";
    h.tileIndex = spec.get_int_attribute("dermis:tileIndex", -1);
    h.tileCount = spec.get_int_attribute("dermis:tileCount", 0);
    h.samplesPerPixel = spec.get_int_attribute("dermis:samplesPerPixel", 0);
    const std::string seed = spec.get_string_attribute("dermis:seed");
    h.seed = std::strtoull(seed.c_str(), nullptr, 10);
    std::istringstream aovs{std::string(spec.get_string_attribute("dermis:aovs"))};
    for (std::string name; std::getline(aovs, name, ',');) {
        Aov a;
        if (!parseAov(name, &a)) return "tile '" + path + "': unknown AOV '" + name + "'";
        h.aovs.push_back(a);
    }
    std::istringstream counts{std::string(spec.get_string_attribute("dermis:channels"))};
    for (std::string n; std::getline(counts, n, ',');)
        h.channels.push_back(std::atoi(n.c_str()));
    int channels = 0;
    for (size_t i = 0; i < h.aovs.size(); ++i) {
        const int n = channelsOf(h, i);
        if (n < 1 || n > 4)
            return "tile '" + path + "': AOV with " + std::to_string(n) + " channels";
        channels += n;
    }
    if (h.aovs.empty() || channels != spec.nchannels || h.channels.size() != h.aovs.size())
        return "tile '" + path + "': its AOVs (" +
               std::string(spec.get_string_attribute("dermis:aovs")) + ") do not match its " +
               std::to_string(spec.nchannels) + " channels";
    if (h.window.empty() || h.window.x0 < 0 || h.window.y0 < 0 || h.window.x1 > h.imageWidth ||
        h.window.y1 > h.imageHeight || spec.full_x != 0 || spec.full_y != 0)
        return "tile '" + path + "': its window " + windowText(h.window) + " is not inside its " +
               std::to_string(h.imageWidth) + "x" + std::to_string(h.imageHeight) + " image";
    if (h.tileCount > 0 &&
        !(h.window == tileWindow(h.tileIndex, h.tileCount, h.imageWidth, h.imageHeight)))
        return "tile '" + path + "': its window " + windowText(h.window) + " is not tile " +
               std::to_string(h.tileIndex) + " of " + std::to_string(h.tileCount);
    if (std::string err = checkImageSize(path, spec.width, spec.height, spec.nchannels, 2);
        !err.empty())
        return err;
    std::vector<float> pixels(size_t(spec.width) * spec.height * spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, pixels.data()))
        return "tile '" + path + "': pixels cannot be read (" + in->geterror() + ")";
    // Channels by name: EXR stores them sorted, not in the order they were written.
    images->clear();
    for (size_t i = 0; i < h.aovs.size(); ++i) {
        const Aov a = h.aovs[i];
        Image img(spec.width, spec.height, channelsOf(h, i));
        for (int c = 0; c < img.channels; ++c) {
            const std::string name = channelName(a, c, img.channels);
            const auto it = std::find(spec.channelnames.begin(), spec.channelnames.end(), name);
            if (it == spec.channelnames.end())
                return "tile '" + path + "': has no channel '" + name + "'";
            const size_t from = size_t(it - spec.channelnames.begin());
            for (size_t i = 0; i < size_t(spec.width) * spec.height; ++i)
                img.pixels[i * img.channels + c] = pixels[i * spec.nchannels + from];
        }
        images->push_back(std::move(img));
    }
    *header = std::move(h);
    return {};
}

std::string mergeTiles(const std::vector<std::string>& paths, TileHeader* frame,
                       std::vector<Image>* images) {
    if (paths.empty()) return "no tiles to merge";
    TileHeader first;
    std::map<int, std::string> byIndex;
    std::vector<uint16_t> owner; // per pixel: 1 + the tile that covers it, 0 for none
    for (size_t t = 0; t < paths.size(); ++t) {
        TileHeader h;
        std::vector<Image> tile;
        if (std::string err = readTile(paths[t], &h, &tile); !err.empty()) return err;
        const std::string& p = paths[t];
        if (t == 0) {
            first = h;
            if (size_t(h.imageWidth) * h.imageHeight > (size_t(1) << 28) || paths.size() > 65535)
                return "tile '" + p + "': a " + std::to_string(h.imageWidth) + "x" +
                       std::to_string(h.imageHeight) + " image in " + std::to_string(paths.size()) +
                       " tiles is more than a merge takes";
            owner.assign(size_t(h.imageWidth) * h.imageHeight, 0);
            images->clear();
            for (const Image& img : tile)
                images->emplace_back(h.imageWidth, h.imageHeight, img.channels);
        } else {
            std::string why;
            if (h.jobKey != first.jobKey)
                why = "different scene or settings: " + firstDifference(first.jobText, h.jobText);
            else if (h.imageWidth != first.imageWidth || h.imageHeight != first.imageHeight)
                why = "different image size";
            else if (h.samplesPerPixel != first.samplesPerPixel)
                why = "different sample count (" + std::to_string(first.samplesPerPixel) +
                      " against " + std::to_string(h.samplesPerPixel) + ")";
            else if (h.seed != first.seed)
                why = "different seed";
            else if (h.aovs != first.aovs || h.channels != first.channels)
                why =
                    "different AOVs (" + aovList(first.aovs) + " against " + aovList(h.aovs) + ")";
            else if (h.fromHydra != first.fromHydra)
                why = "one is dermis-hdrender's, the other dermis render's";
            else if (h.tileCount != first.tileCount)
                why = "cut into " + std::to_string(h.tileCount) + " tiles, not " +
                      std::to_string(first.tileCount);
            if (!why.empty())
                return "tile '" + p + "' does not belong with '" + paths[0] + "': " + why;
        }
        if (h.tileCount > 0) {
            const auto [it, fresh] = byIndex.emplace(h.tileIndex, p);
            if (!fresh)
                return "tile " + std::to_string(h.tileIndex) + " of " +
                       std::to_string(h.tileCount) + " is given twice: '" + it->second + "' and '" +
                       p + "'";
        }
        const PixelWindow& w = h.window;
        for (int y = w.y0; y < w.y1; ++y)
            for (int x = w.x0; x < w.x1; ++x) {
                uint16_t& o = owner[size_t(y) * h.imageWidth + x];
                if (o)
                    return "tile '" + p + "' overlaps tile '" + paths[o - 1] + "' (pixel " +
                           std::to_string(x) + ", " + std::to_string(y) + ")";
                o = uint16_t(t + 1);
            }
        for (size_t a = 0; a < tile.size(); ++a) {
            Image& full = (*images)[a];
            for (int y = 0; y < w.height(); ++y)
                std::copy_n(tile[a].at(0, y), size_t(w.width()) * full.channels,
                            full.at(w.x0, w.y0 + y));
        }
    }
    const auto hole = std::find(owner.begin(), owner.end(), uint16_t(0));
    if (hole != owner.end()) {
        std::string missing;
        for (int i = 0; i < first.tileCount; ++i)
            if (!byIndex.count(i)) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
        const size_t i = size_t(hole - owner.begin());
        return "the tiles do not cover the image: pixel " + std::to_string(i % first.imageWidth) +
               ", " + std::to_string(i / first.imageWidth) + " is in none" +
               (missing.empty() ? std::string()
                                : " (missing tile(s) " + missing + " of " +
                                      std::to_string(first.tileCount) + ")");
    }
    *frame = first;
    frame->window = {0, 0, first.imageWidth, first.imageHeight};
    frame->tileIndex = -1;
    return {};
}

} // namespace dermis
