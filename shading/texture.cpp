#include "texture.h"

#include "color.h"
#include "core/image.h"
#include "core/log.h"
#include "packed_texture.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/texture.h>

#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <unistd.h>

namespace dermis {

namespace OIIO = OIIO_NAMESPACE;
namespace fs = std::filesystem;

// What a file was when an entry read it: a store kept between World builds must read a file
// again once it changed on disk (a texture re-exported during a lookdev session).
struct FileStamp {
    int64_t mtime = -1;
    uint64_t size = 0;
    bool operator==(const FileStamp& o) const { return mtime == o.mtime && size == o.size; }
};

static FileStamp stampOf(const std::string& path) {
    std::error_code ec;
    FileStamp s;
    const auto t = fs::last_write_time(path, ec);
    if (ec) return s;
    s.mtime = int64_t(t.time_since_epoch().count());
    s.size = uint64_t(fs::file_size(path, ec));
    return s;
}

static bool sameRef(const TextureRef& r, const TextureRef& ref) {
    return r.path == ref.path && r.colorSpace == ref.colorSpace && r.wrapS == ref.wrapS &&
           r.wrapT == ref.wrapT && r.uvScale == ref.uvScale && r.uvOffset == ref.uvOffset &&
           r.uvRotation == ref.uvRotation && r.scale == ref.scale && r.bias == ref.bias &&
           r.fallback == ref.fallback && r.flipV == ref.flipV;
}

struct TextureEntry {
    TextureRef ref;
    std::vector<TextureRef> packedRefs;       // the maps of a packed set
    std::vector<FileStamp> stamps;            // of ref.path, or of each packed map
    std::shared_ptr<CompactNormalSet> packed; // in-memory set (addPacked), else null
    std::string resolvedPath;                 // the file the TextureSystem reads
    OIIO::TextureSystem::TextureHandle* handle = nullptr;
    int channels = 0;
    int width = 0, height = 0; // of the finest level
    bool valid = false;
    bool usedThisBuild = true; // added or found since the last beginBuild()
    bool released = false;     // freed by endBuild(): never found again
};

struct TextureStore::Impl {
    OIIO::TextureSystem* system = nullptr;
    std::vector<TextureEntry> entries;
    mutable std::mutex mutex;
};

namespace {

std::string hexHash(const std::string& s) {
    uint64_t h = 1469598103934665603ULL; // FNV-1a
    for (unsigned char c : s) {
        h ^= c;
        h *= 1099511628211ULL;
    }
    char buf[17];
    std::snprintf(buf, sizeof(buf), "%016llx", (unsigned long long)h);
    return buf;
}

OIIO::TextureOpt::Wrap toOiio(TextureWrap w) {
    switch (w) {
    case TextureWrap::Clamp:
        return OIIO::TextureOpt::WrapClamp;
    case TextureWrap::Mirror:
        return OIIO::TextureOpt::WrapMirror;
    case TextureWrap::Black:
        return OIIO::TextureOpt::WrapBlack;
    default:
        return OIIO::TextureOpt::WrapPeriodic;
    }
}

// Decides the file's colour space, and converts it to a linear mipmapped
// cache file when it is neither linear nor data. Returns the path to read.
std::string prepareFile(const TextureRef& ref, std::string* error) {
    // The same header walk as readImage: a texture named by a stage or a glTF file is input
    // like any other, and OpenImageIO's readers trust the headers they are given.
    if (*error = checkImageFile(ref.path); !error->empty()) return {};
    auto in = OIIO::ImageInput::open(ref.path);
    if (!in) {
        *error = "texture '" + ref.path + "': cannot read (" + OIIO::geterror() + ")";
        return {};
    }
    const OIIO::ImageSpec spec = in->spec();
    const bool tiledMips = spec.tile_width > 0 && in->seek_subimage(0, 1);
    in->close();
    std::string cs = ref.colorSpace;
    if (cs.empty() || cs == "auto")
        cs = spec.format.is_floating_point() ? "lin_rec709" : "srgb_texture";
    ColorManager& cm = ColorManager::instance();
    const bool asIs = cm.isData(cs) || cm.isSceneLinear(cs);
    // Memory before anything is decoded: a tiled, mipmapped file is read a tile at a time; an
    // untiled one whole (the TextureSystem builds its pyramid in memory); a converted one is
    // read as floats, converted and written again.
    const double copies = asIs ? (tiledMips ? 0.0 : 2.0) : 3.0;
    if (*error = checkImageSize(ref.path, spec.width, spec.height, spec.nchannels, copies);
        !error->empty())
        return {};
    if (asIs) return ref.path;

    std::error_code ec;
    const auto mtime = fs::last_write_time(ref.path, ec).time_since_epoch().count();
    const std::string key = hexHash(
        fs::absolute(ref.path, ec).string() + "|" + std::to_string(fs::file_size(ref.path, ec)) +
        "|" + std::to_string(mtime) + "|" + cm.canonicalName(cs) + "|" + cm.configPath());
    const fs::path dir = TextureStore::cacheDirectory();
    const fs::path cached = dir / (fs::path(ref.path).stem().string() + "-" + key + ".exr");
    if (fs::exists(cached, ec)) return cached.string();

    OIIO::ImageBuf buf(ref.path);
    if (!buf.read(0, 0, true, OIIO::TypeDesc::FLOAT)) {
        *error = "texture '" + ref.path + "': corrupt (" + buf.geterror() + ")";
        return {};
    }
    const OIIO::ImageSpec& s = buf.spec();
    Image img(s.width, s.height, s.nchannels);
    buf.get_pixels(buf.roi(), OIIO::TypeDesc::FLOAT, img.pixels.data());
    for (float& p : img.pixels)
        if (!std::isfinite(p)) p = 0;
    const std::string err = cm.toSceneLinear(img, cs);
    if (!err.empty()) {
        logWarning("texture '" + ref.path + "': " + err + "; used without conversion");
        return ref.path;
    }
    OIIO::ImageBuf linear(
        OIIO::ImageSpec(img.width, img.height, img.channels, OIIO::TypeDesc::FLOAT),
        img.pixels.data());
    fs::create_directories(dir, ec);
    const fs::path tmp = dir / (".tmp-" + key + "-" + std::to_string(::getpid()) + ".exr");
    OIIO::ImageSpec config;
    config.attribute("maketx:filtername", "box");
    config.attribute("maketx:highlightcomp", 0);
    config.set_format(OIIO::TypeDesc::HALF);
    config.tile_width = config.tile_height = 64;
    if (!OIIO::ImageBufAlgo::make_texture(OIIO::ImageBufAlgo::MakeTxTexture, linear, tmp.string(),
                                          config)) {
        logWarning("texture '" + ref.path + "': could not write the linear cache file in '" +
                   dir.string() + "' (" + OIIO::geterror() + "); filtering in file space");
        fs::remove(tmp, ec);
        return ref.path;
    }
    fs::rename(tmp, cached, ec);
    return ec ? tmp.string() : cached.string();
}

} // namespace

std::string TextureStore::cacheDirectory() {
    if (const char* d = std::getenv("DERMIS_TEXTURE_CACHE"); d && *d) return d;
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x)
        return (fs::path(x) / "dermis" / "textures").string();
    if (const char* home = std::getenv("HOME"); home && *home)
        return (fs::path(home) / ".cache" / "dermis" / "textures").string();
    return (fs::temp_directory_path() / "dermis-textures").string();
}

TextureStore::TextureStore() : impl_(new Impl) {
    // One process-wide TextureSystem, never destroyed: OIIO 2.4's destroy()
    // frees its implementation through the wrong type (AddressSanitizer reports
    // it), and a shared cache serves every store (CLI, Hydra delegates) anyway.
    static OIIO::TextureSystem* shared = [] {
        OIIO::TextureSystem* ts = OIIO::TextureSystem::create(true);
        ts->attribute("automip", 1);
        ts->attribute("autotile", 64);
        ts->attribute("max_memory_MB", 2048.0f);
        return ts;
    }();
    impl_->system = shared;
}

TextureStore::~TextureStore() = default;

TextureHandle TextureStore::add(const TextureRef& ref) {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    const std::vector<FileStamp> stamps{stampOf(ref.path)};
    for (size_t i = 0; i < impl_->entries.size(); ++i) {
        TextureEntry& e = impl_->entries[i];
        if (!e.released && e.packedRefs.empty() && sameRef(e.ref, ref) && e.stamps == stamps) {
            e.usedThisBuild = true;
            return TextureHandle(i);
        }
    }
    TextureEntry e;
    e.ref = ref;
    e.stamps = stamps;
    std::error_code ec;
    if (ref.path.empty()) {
        logOnce(LogLevel::Warning, "tex:" + ref.path, "texture with an empty path: using fallback");
    } else if (!fs::exists(ref.path, ec)) {
        logOnce(LogLevel::Warning, "tex:" + ref.path,
                "texture '" + ref.path + "': file not found; using a constant fallback");
    } else {
        std::string error;
        e.resolvedPath = prepareFile(ref, &error);
        if (!e.resolvedPath.empty()) {
            // The cache is process-wide: forget what it knew of a file that may have changed.
            impl_->system->invalidate(OIIO::ustring(e.resolvedPath), false);
            e.handle = impl_->system->get_texture_handle(OIIO::ustring(e.resolvedPath));
            const OIIO::ImageSpec* spec =
                e.handle ? impl_->system->imagespec(e.handle, nullptr) : nullptr;
            if (spec) {
                e.channels = spec->nchannels;
                e.width = spec->width;
                e.height = spec->height;
                e.valid = true;
            } else {
                error =
                    "texture '" + ref.path + "': unreadable (" + impl_->system->geterror() + ")";
            }
        }
        if (!e.valid)
            logOnce(LogLevel::Warning, "tex:" + ref.path, error + "; using a constant fallback");
    }
    impl_->entries.push_back(std::move(e));
    return TextureHandle(impl_->entries.size() - 1);
}

const TextureRef& TextureStore::ref(TextureHandle h) const {
    return impl_->entries.at(h).ref;
}
bool TextureStore::isValid(TextureHandle h) const {
    return h >= 0 && size_t(h) < impl_->entries.size() && impl_->entries[h].valid;
}
int TextureStore::channels(TextureHandle h) const {
    return impl_->entries.at(h).channels;
}
int TextureStore::width(TextureHandle h) const {
    return isValid(h) ? impl_->entries[h].width : 0;
}
int TextureStore::height(TextureHandle h) const {
    return isValid(h) ? impl_->entries[h].height : 0;
}
size_t TextureStore::size() const {
    return impl_->entries.size();
}

void TextureStore::beginBuild() {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    for (TextureEntry& e : impl_->entries)
        e.usedThisBuild = false;
}

size_t TextureStore::endBuild() {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    size_t released = 0;
    for (TextureEntry& e : impl_->entries) {
        if (e.usedThisBuild || e.released) continue;
        // The TextureSystem's handle is only dropped: its tiles live in OpenImageIO's bounded
        // cache, and another entry may read the same file with other parameters.
        e.packed.reset();
        e.packedRefs.clear();
        e.stamps.clear();
        e.handle = nullptr;
        e.valid = false;
        e.released = true;
        ++released;
    }
    return released;
}

size_t TextureStore::packedBytes(TextureHandle h) const {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    if (h < 0 || size_t(h) >= impl_->entries.size()) return 0;
    const TextureEntry& e = impl_->entries[h];
    return e.packed ? e.packed->bytes() : 0;
}

size_t TextureStore::residentBytes() const {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    size_t bytes = 0;
    for (const TextureEntry& e : impl_->entries)
        if (e.packed) bytes += e.packed->bytes();
    return bytes;
}

Vec2 applyUvTransform(const TextureRef& ref, Vec2 uv) {
    // KHR_texture_transform order: scale, then rotate, then translate.
    Vec2 p = uv * ref.uvScale;
    if (ref.uvRotation != 0) {
        const float c = std::cos(ref.uvRotation), s = std::sin(ref.uvRotation);
        p = Vec2(c * p.x - s * p.y, s * p.x + c * p.y);
    }
    return p + ref.uvOffset;
}

// One filtered OIIO look-up of `nc` channels; false when it fails or yields a non-finite value.
bool TextureStore::sampleRaw(TextureHandle h, Vec2 uv, float width, int nc, float* out) const {
    const TextureEntry& e = impl_->entries[h];
    const TextureRef& r = e.ref;
    if (!e.valid || !isFinite(uv)) return false;
    const Vec2 st = applyUvTransform(r, uv);
    OIIO::TextureOpt opt;
    opt.swrap = toOiio(r.wrapS);
    opt.twrap = toOiio(r.wrapT);
    opt.fill = 0.0f;
    // Trilinear, bilinear within a level: a path tracer filters over many samples
    // anyway, and this is several times cheaper than OIIO's anisotropic bicubic default.
    opt.mipmode = OIIO::TextureOpt::MipModeTrilinear;
    opt.interpmode = OIIO::TextureOpt::InterpBilinear;
    const float w = std::isfinite(width) ? std::min(std::max(width, 0.0f), 1.0f) : 0.0f;
    const float t = r.flipV ? 1.0f - st.y : st.y;
    if (!impl_->system->texture(e.handle, nullptr, opt, st.x, t, w, 0, 0, w, nc, out)) return false;
    for (int c = 0; c < nc; ++c)
        if (!std::isfinite(out[c])) {
            logOnce(LogLevel::Warning, "texnan:" + r.path,
                    "texture '" + r.path + "': NaN or Inf texels; replaced by the fallback");
            return false;
        }
    return true;
}

Vec4 TextureStore::lookup(TextureHandle h, Vec2 uv, float width) const {
    const TextureEntry& e = impl_->entries[h];
    float out[4] = {0, 0, 0, 1};
    const int nc = std::min(e.channels, 4);
    if (!sampleRaw(h, uv, width, nc, out)) return e.ref.fallback;
    if (nc == 1) out[1] = out[2] = out[0];
    if (nc == 2) {
        out[3] = out[1];
        out[1] = out[2] = out[0];
    }
    return Vec4(out[0], out[1], out[2], out[3]) * e.ref.scale + e.ref.bias;
}

bool readDataMap(const TextureRef& ref, Image* out) {
    if (!readImage(ref.path, *out).ok || out->channels < 3) return false;
    for (int y = 0; y < out->height; ++y)
        for (int x = 0; x < out->width; ++x) {
            float* p = out->at(x, y);
            for (int c = 0; c < 3; ++c) {
                const float v = p[c] * ref.scale[c] + ref.bias[c];
                p[c] = std::isfinite(v) ? v : ref.fallback[c];
            }
        }
    return true;
}

TextureHandle TextureStore::addPacked(const std::vector<TextureRef>& refs) {
    if (refs.empty() || refs.size() > 4) return -1;
    ColorManager& cm = ColorManager::instance();
    for (const TextureRef& r : refs)
        if (r.uvScale != refs[0].uvScale || r.uvOffset != refs[0].uvOffset ||
            r.uvRotation != refs[0].uvRotation || r.wrapS != refs[0].wrapS ||
            r.wrapT != refs[0].wrapT || r.flipV != refs[0].flipV ||
            !(r.colorSpace == "raw" || cm.isData(r.colorSpace)))
            return -1; // different look-up coordinates, or colour data: look up one by one
    std::vector<FileStamp> stamps;
    for (const TextureRef& r : refs)
        stamps.push_back(stampOf(r.path));
    {
        std::lock_guard<std::mutex> lock(impl_->mutex);
        for (size_t i = 0; i < impl_->entries.size(); ++i) {
            TextureEntry& e = impl_->entries[i];
            if (!e.released && e.packedRefs.size() == refs.size() && e.stamps == stamps &&
                std::equal(refs.begin(), refs.end(), e.packedRefs.begin(), sameRef)) {
                e.usedThisBuild = true;
                return TextureHandle(i);
            }
        }
    }
    // One map at a time: a 4096^2 set never holds more than one map's floats beside the codes.
    std::unique_ptr<CompactNormalSet> set;
    int w = 0, h = 0;
    for (size_t i = 0; i < refs.size(); ++i) {
        Image image;
        if (!readDataMap(refs[i], &image)) return -1;
        if (!set) {
            w = image.width;
            h = image.height;
            set = std::make_unique<CompactNormalSet>(w, h, int(refs.size()), refs[0].wrapS,
                                                     refs[0].wrapT);
        }
        if (image.width != w || image.height != h) return -1;
        set->setNormal(int(i), image);
    }
    TextureEntry e;
    e.ref = refs[0];
    e.ref.scale = Vec4(1);
    e.ref.bias = Vec4(0);
    e.channels = int(3 * refs.size());
    e.width = w;
    e.height = h;
    e.valid = true;
    e.packedRefs = refs;
    e.stamps = stamps;
    e.packed = std::move(set);
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->entries.push_back(std::move(e));
    return TextureHandle(impl_->entries.size() - 1);
}

bool TextureStore::lookupPacked(TextureHandle h, Vec2 uv, float width, int first, int count,
                                Vec3* out) const {
    const TextureEntry& e = impl_->entries[h];
    if (!e.packed || count < 1 || 3 * (first + count) > e.channels || !isFinite(uv)) return false;
    Vec2 st = applyUvTransform(e.ref, uv);
    if (e.ref.flipV) st.y = 1 - st.y;
    if (!isFinite(st)) return false;
    e.packed->lookup(st, width, first, count, out);
    return true;
}

} // namespace dermis
