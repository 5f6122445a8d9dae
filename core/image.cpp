#include "image.h"

#include <OpenImageIO/imageio.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <unistd.h>

namespace dermis {

namespace OIIO = OIIO_NAMESPACE;

namespace {

// libpng and OpenEXR allocate (and zero-fill) a buffer of a PNG chunk's or an EXR header
// attribute's declared length, up to 2 GB, before they read it: a few hundred corrupt bytes
// cost seconds and gigabytes (both found by fuzz_imageset). A file whose chunks or attributes
// claim more bytes than it holds is refused before OpenImageIO opens it, and so is an EXR
// whose data window is over the memory limit (OpenEXR sizes its buffers on opening).
bool pngChunksFit(std::ifstream& f, uint64_t size, std::string* why) {
    for (uint64_t pos = 8; pos + 12 <= size;) {
        unsigned char chunk[8];
        f.seekg(std::streamoff(pos));
        if (!f.read(reinterpret_cast<char*>(chunk), 8)) break;
        const uint64_t length = (uint64_t(chunk[0]) << 24) | (uint64_t(chunk[1]) << 16) |
                                (uint64_t(chunk[2]) << 8) | uint64_t(chunk[3]);
        const std::string type(reinterpret_cast<const char*>(chunk + 4), 4);
        if (length > size - pos - 12) {
            *why = "corrupt or truncated (PNG chunk '" + type + "' claims " +
                   std::to_string(length) + " bytes, past the end of the file)";
            return false;
        }
        if (type == "IEND") break;
        pos += 12 + length;
    }
    return true;
}

// EXR stores its integers little-endian.
uint32_t littleEndian32(const unsigned char* b) {
    return uint32_t(b[0]) | (uint32_t(b[1]) << 8) | (uint32_t(b[2]) << 16) | (uint32_t(b[3]) << 24);
}

// The attribute types OpenEXR reads as a fixed number of bytes, whatever size the file gives.
const std::map<std::string, int64_t> kFixedSizeExrTypes = {{"box2i", 16},
                                                           {"box2f", 16},
                                                           {"v2i", 8},
                                                           {"v2f", 8},
                                                           {"v2d", 16},
                                                           {"v3i", 12},
                                                           {"v3f", 12},
                                                           {"v3d", 24},
                                                           {"m33f", 36},
                                                           {"m33d", 72},
                                                           {"m44f", 64},
                                                           {"m44d", 128},
                                                           {"int", 4},
                                                           {"float", 4},
                                                           {"double", 8},
                                                           {"compression", 1},
                                                           {"envmap", 1},
                                                           {"lineOrder", 1},
                                                           {"chromaticities", 32},
                                                           {"keycode", 28},
                                                           {"timecode", 8},
                                                           {"rational", 8},
                                                           {"tiledesc", 9},
                                                           {"deepImageState", 1}};

std::string printable(std::string s) {
    for (char& c : s)
        if (c < 32 || c > 126) c = '?';
    return s;
}

bool exrHeadersFit(std::ifstream& f, uint64_t size, std::string* why) {
    unsigned char version[4];
    f.seekg(4);
    if (!f.read(reinterpret_cast<char*>(version), 4)) return true;
    const bool multipart = version[1] & 0x10;
    // OpenEXR reads a name up to its length limit and takes what follows for the next field: an
    // over-long name makes it read text as an attribute's size, and allocate up to 2 GB for it
    // (found by fuzz_imageset). Such a header is refused here.
    const size_t nameLimit = (version[1] & 0x04) ? 255 : 31;
    uint64_t pos = 8;
    enum class Name { Ok, End, TooLong };
    const auto readName = [&](std::string* out) {
        out->clear();
        for (int c; (c = f.get()) != EOF; ++pos) {
            if (c == 0) {
                ++pos;
                return Name::Ok;
            }
            if (out->size() >= nameLimit) return Name::TooLong;
            out->push_back(char(c));
        }
        return Name::End; // truncated: OpenEXR reports it
    };
    const auto tooLong = [&](const std::string& start) {
        *why = "corrupt (an EXR attribute name or type, starting '" + printable(start) +
               "', is longer than " + std::to_string(nameLimit) + " characters)";
        return false;
    };
    int channels = 0;
    for (bool more = true; more;) {
        more = false;
        std::string name, type;
        for (Name r; (r = readName(&name)) != Name::End && !name.empty();) {
            if (r == Name::TooLong) return tooLong(name);
            unsigned char n[4];
            const Name t = readName(&type);
            if (t == Name::TooLong) return tooLong(type);
            if (t == Name::End || !f.read(reinterpret_cast<char*>(n), 4)) return true;
            pos += 4;
            const int64_t length = int32_t(littleEndian32(n));
            if (length < 0 || uint64_t(length) > size - std::min(pos, size)) {
                *why = "corrupt or truncated (EXR attribute '" + name + "' claims " +
                       std::to_string(length) + " bytes, past the end of the file)";
                return false;
            }
            // OpenEXR reads most attributes by their type, not by the size the file gives:
            // where the two differ it reads on from the wrong place, and takes whatever it
            // finds for the next attribute's size (found by fuzz_imageset). Such headers are
            // refused, so that this walk and OpenEXR's stay in step.
            const auto mismatch = [&](const std::string& expected) {
                *why = "corrupt (EXR attribute '" + printable(name) + "' of type '" +
                       printable(type) + "' says " + std::to_string(length) + " bytes, its " +
                       expected;
                return false;
            };
            if (auto it = kFixedSizeExrTypes.find(type); it != kFixedSizeExrTypes.end()) {
                if (length != it->second)
                    return mismatch("type has " + std::to_string(it->second) + ")");
            } else if (type == "chlist") {
                if (length > (1 << 20)) return mismatch("channel list is not that long)");
                std::string list(size_t(length), '\0');
                if (!f.read(list.data(), length)) return true; // truncated: OpenEXR reports it
                // Each channel: a name, its terminating 0 and 16 bytes; a 0 ends the list.
                size_t i = 0;
                int count = 0;
                for (; i < list.size() && list[i] != 0; ++count) {
                    const size_t end = list.find('\0', i);
                    if (end == std::string::npos || end - i > 255)
                        return mismatch("entries differ)");
                    i = end + 17;
                }
                if (i + 1 != list.size())
                    return mismatch("entries take " + std::to_string(i + 1) + ")");
                if (name == "channels") channels = count;
            } else if (type == "preview") {
                unsigned char b[8];
                if (length < 8 || !f.read(reinterpret_cast<char*>(b), 8))
                    return mismatch("preview needs 8 bytes of size)");
                const uint64_t pw = littleEndian32(b);
                const uint64_t ph = littleEndian32(b + 4);
                if (pw > (1u << 20) || ph > (1u << 20) || 8 + 4 * pw * ph != uint64_t(length))
                    return mismatch("preview's pixels differ)");
            } else if (type == "stringvector") {
                // Strings of their own int32 length each, which must stay inside the attribute.
                int64_t used = 0;
                while (used < length) {
                    unsigned char b[4];
                    if (length - used < 4 || !f.read(reinterpret_cast<char*>(b), 4))
                        return mismatch("strings run past it)");
                    const int64_t n = int32_t(littleEndian32(b));
                    used += 4;
                    if (n < 0 || n > length - used) return mismatch("strings run past it)");
                    used += n;
                    f.seekg(std::streamoff(pos + uint64_t(used)));
                }
            }
            if (name == "dataWindow" && type == "box2i") {
                // OpenEXR allocates its line buffers when the file is opened, before
                // readImage() can check the size against the memory limit: check it here.
                unsigned char b[16];
                if (f.read(reinterpret_cast<char*>(b), 16)) {
                    int32_t box[4];
                    for (int k = 0; k < 4; ++k)
                        box[k] = int32_t(littleEndian32(b + 4 * k));
                    const double w = double(box[2]) - box[0] + 1, h = double(box[3]) - box[1] + 1;
                    const double bytes = 2.0 * w * h * std::max(channels, 1) * sizeof(float);
                    if (w > 0 && h > 0 && bytes > double(imageMemoryLimit())) {
                        *why = "EXR data window " + std::to_string(int64_t(w)) + "x" +
                               std::to_string(int64_t(h)) + " would need " +
                               std::to_string(int64_t(bytes / (1 << 20))) +
                               " MB, over the limit of " +
                               std::to_string(imageMemoryLimit() >> 20) +
                               " MB (DERMIS_MAX_IMAGE_MB raises it)";
                        return false;
                    }
                }
            }
            pos += uint64_t(length);
            f.clear();
            f.seekg(std::streamoff(pos));
            more = multipart; // a multi-part file has another header after this one
        }
    }
    return true;
}

bool headersFit(const std::string& path, std::string* why) {
    std::ifstream f(path, std::ios::binary);
    char head[8];
    if (!f.read(head, 8)) return true;
    f.seekg(0, std::ios::end);
    const uint64_t size = uint64_t(f.tellg());
    if (std::memcmp(head, "\x89PNG\r\n\x1a\n", 8) == 0) return pngChunksFit(f, size, why);
    if (std::memcmp(head, "\x76\x2f\x31\x01", 4) == 0) return exrHeadersFit(f, size, why);
    return true;
}

} // namespace

std::string checkImageFile(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) return "image '" + path + "': file not found";
    if (std::string why; !headersFit(path, &why)) return "image '" + path + "': " + why;
    return "";
}

std::string checkImageSize(const std::string& path, int64_t width, int64_t height, int64_t channels,
                           double floatCopies) {
    const std::string dims =
        std::to_string(width) + "x" + std::to_string(height) + "x" + std::to_string(channels);
    if (width <= 0 || height <= 0 || channels <= 0 || width * height > (int64_t(1) << 30))
        return "image '" + path + "': unusable size " + dims;
    const double bytes = floatCopies * double(width) * height * channels * sizeof(float);
    if (bytes > double(imageMemoryLimit()))
        return "image '" + path + "': " + dims + " would need " +
               std::to_string(int64_t(bytes / (1 << 20))) + " MB, over the limit of " +
               std::to_string(imageMemoryLimit() >> 20) + " MB (DERMIS_MAX_IMAGE_MB raises it)";
    return "";
}

ImageReadResult readImage(const std::string& path, Image& out) {
    ImageReadResult r;
    if (r.error = checkImageFile(path); !r.error.empty()) return r;
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        r.error = "image '" + path + "': cannot read (" + OIIO::geterror() + ")";
        return r;
    }
    const OIIO::ImageSpec& spec = in->spec();
    // Twice: our float copy and the reader's own buffer in the file's format.
    if (r.error = checkImageSize(path, spec.width, spec.height, spec.nchannels, 2.0);
        !r.error.empty())
        return r;
    // OpenImageIO 2.4 sizes a TIFF's strip buffers (two of them) by its RowsPerStrip as the file
    // says, even past the image's height, where libtiff would stop (found by fuzz_imageset).
    if (const int rows = spec.get_int_attribute("tiff:RowsPerStrip", 0); rows > spec.height) {
        const double bytes = 2.0 * double(spec.scanline_bytes(true)) * rows;
        if (bytes > double(imageMemoryLimit())) {
            r.error = "image '" + path + "': TIFF strips of " + std::to_string(rows) +
                      " rows (RowsPerStrip, past its height of " + std::to_string(spec.height) +
                      ") would need " + std::to_string(int64_t(bytes / (1 << 20))) +
                      " MB, over the limit of " + std::to_string(imageMemoryLimit() >> 20) + " MB";
            return r;
        }
    }
    Image img(spec.width, spec.height, spec.nchannels);
    // Read in the file's own format (TypeUnknown) into a buffer of the image's size, then
    // convert: asked for a conversion, OIIO 2.4 allocates a working buffer of about 64 MB
    // whatever the image's size. Files with a format per channel take OIIO's conversion.
    bool read = false;
    if (!spec.channelformats.empty()) {
        read = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.pixels.data());
    } else if (spec.format == OIIO::TypeDesc::FLOAT) {
        read = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeUnknown, img.pixels.data());
    } else {
        std::vector<unsigned char> native(spec.image_bytes(true));
        read = in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeUnknown, native.data()) &&
               OIIO::convert_image(spec.nchannels, spec.width, spec.height, 1, native.data(),
                                   spec.format, OIIO::AutoStride, OIIO::AutoStride,
                                   OIIO::AutoStride, img.pixels.data(), OIIO::TypeDesc::FLOAT,
                                   OIIO::AutoStride, OIIO::AutoStride, OIIO::AutoStride);
    }
    if (!read) {
        r.error = "image '" + path + "': corrupt or truncated (" + in->geterror() + ")";
        return r;
    }
    r.bitsPerChannel = int(spec.format.size() * 8);
    r.isFloat = spec.format.is_floating_point();
    r.fileColorSpace = spec.get_string_attribute("oiio:ColorSpace");
    out = std::move(img);
    r.ok = true;
    return r;
}

namespace {
std::atomic<size_t>& memoryLimit() {
    static std::atomic<size_t> limit{[] {
        const char* env = std::getenv("DERMIS_MAX_IMAGE_MB");
        const long long mb = env ? std::atoll(env) : 0;
        return mb > 0 ? size_t(mb) << 20 : size_t(4) << 30;
    }()};
    return limit;
}
} // namespace

void setImageMemoryLimit(size_t bytes) {
    memoryLimit() = bytes;
}
size_t imageMemoryLimit() {
    return memoryLimit();
}

std::string writeFileAtomic(const std::string& path,
                            const std::function<std::string(const std::string& tmp)>& write) {
    namespace fs = std::filesystem;
    const fs::path target(path);
    std::error_code ec;
    if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
    static std::atomic<int> counter{0};
    const fs::path tmp =
        target.parent_path() / (".tmp-" + std::to_string(getpid()) + "-" +
                                std::to_string(counter++) + "-" + target.filename().string());
    const std::string err = write(tmp.string());
    if (!err.empty()) {
        fs::remove(tmp, ec);
        return err;
    }
    fs::rename(tmp, target, ec);
    if (ec) {
        fs::remove(tmp, ec);
        return "file '" + path + "': cannot rename into place (" + ec.message() + ")";
    }
    return {};
}

std::string writeImageAtomic(const std::string& path, const Image& image, int bits) {
    if (image.empty()) return "image '" + path + "': nothing to write (empty image)";
    return writeFileAtomic(path, [&](const std::string& tmp) -> std::string {
        auto outFile = OIIO::ImageOutput::create(tmp);
        if (!outFile) return "image '" + path + "': no writer for this format";
        OIIO::TypeDesc fmt = bits == 8    ? OIIO::TypeDesc::UINT8
                             : bits == 16 ? OIIO::TypeDesc::UINT16
                                          : OIIO::TypeDesc::FLOAT;
        const std::string ext = std::filesystem::path(path).extension().string();
        if (bits == 16 && (ext == ".exr" || ext == ".EXR")) fmt = OIIO::TypeDesc::HALF;
        OIIO::ImageSpec spec(image.width, image.height, image.channels, fmt);
        if (image.channels == 4) spec.alpha_channel = 3;
        if (!outFile->open(tmp, spec) ||
            !outFile->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data()) || !outFile->close())
            return "image '" + path + "': write failed (" + outFile->geterror() + ")";
        return {};
    });
}

std::string writeLayeredExr(const std::string& path, const std::vector<const Image*>& images,
                            const std::vector<std::string>& names, const ExrHeader& header) {
    if (images.empty() || images[0]->empty())
        return "image '" + path + "': nothing to write (no image)";
    const int w = images[0]->width, h = images[0]->height;
    size_t n = 0;
    for (const Image* img : images) {
        if (img->width != w || img->height != h)
            return "image '" + path + "': its layers are not all " + std::to_string(w) + "x" +
                   std::to_string(h);
        n += size_t(img->channels);
    }
    if (names.size() != n)
        return "image '" + path + "': " + std::to_string(names.size()) + " channel names for " +
               std::to_string(n) + " channels";
    std::vector<float> pixels(size_t(w) * h * n);
    for (size_t i = 0; i < size_t(w) * h; ++i) {
        size_t ch = 0;
        for (const Image* img : images)
            for (int c = 0; c < img->channels; ++c)
                pixels[i * n + ch++] = img->pixels[i * size_t(img->channels) + size_t(c)];
    }
    return writeFileAtomic(path, [&](const std::string& tmp) -> std::string {
        auto out = OIIO::ImageOutput::create(tmp);
        if (!out) return "image '" + path + "': no writer for this format (it must be .exr)";
        OIIO::ImageSpec spec(w, h, int(n), OIIO::TypeDesc::FLOAT);
        spec.channelnames = names;
        spec.x = header.x;
        spec.y = header.y;
        spec.full_x = spec.full_y = 0;
        spec.full_width = header.fullWidth > 0 ? header.fullWidth : w;
        spec.full_height = header.fullHeight > 0 ? header.fullHeight : h;
        spec.attribute("compression", "zip");
        for (const auto& [key, value] : header.strings)
            spec.attribute(key, value);
        for (const auto& [key, value] : header.ints)
            spec.attribute(key, value);
        if (!out->open(tmp, spec) || !out->write_image(OIIO::TypeDesc::FLOAT, pixels.data()) ||
            !out->close())
            return "image '" + path + "': write failed (" + out->geterror() + ")";
        return {};
    });
}

} // namespace dermis
