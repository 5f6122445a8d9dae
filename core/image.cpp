#include "image.h"

#include <OpenImageIO/imageio.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <unistd.h>

namespace dermis {

namespace OIIO = OIIO_NAMESPACE;

ImageReadResult readImage(const std::string& path, Image& out) {
    ImageReadResult r;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        r.error = "image '" + path + "': file not found";
        return r;
    }
    auto in = OIIO::ImageInput::open(path);
    if (!in) {
        r.error = "image '" + path + "': cannot read (" + OIIO::geterror() + ")";
        return r;
    }
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 ||
        int64_t(spec.width) * spec.height > (int64_t(1) << 30)) {
        r.error = "image '" + path + "': unusable size " + std::to_string(spec.width) + "x" +
                  std::to_string(spec.height) + "x" + std::to_string(spec.nchannels);
        return r;
    }
    Image img(spec.width, spec.height, spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, img.pixels.data())) {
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

std::string writeImageAtomic(const std::string& path, const Image& image, int bits) {
    namespace fs = std::filesystem;
    if (image.empty()) return "image '" + path + "': nothing to write (empty image)";
    const fs::path target(path);
    std::error_code ec;
    if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
    static std::atomic<int> counter{0};
    // Keep the extension so that OIIO picks the right writer for the temporary file.
    const fs::path tmp =
        target.parent_path() / (".tmp-" + std::to_string(getpid()) + "-" +
                                std::to_string(counter++) + "-" + target.filename().string());
    auto outFile = OIIO::ImageOutput::create(tmp.string());
    if (!outFile) return "image '" + path + "': no writer for this format";
    OIIO::TypeDesc fmt = bits == 8    ? OIIO::TypeDesc::UINT8
                         : bits == 16 ? OIIO::TypeDesc::UINT16
                                      : OIIO::TypeDesc::FLOAT;
    const std::string ext = target.extension().string();
    if (bits == 16 && (ext == ".exr" || ext == ".EXR")) fmt = OIIO::TypeDesc::HALF;
    OIIO::ImageSpec spec(image.width, image.height, image.channels, fmt);
    if (image.channels == 4) spec.alpha_channel = 3;
    if (!outFile->open(tmp.string(), spec) ||
        !outFile->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data()) || !outFile->close()) {
        fs::remove(tmp, ec);
        return "image '" + path + "': write failed (" + outFile->geterror() + ")";
    }
    fs::rename(tmp, target, ec);
    if (ec) {
        fs::remove(tmp, ec);
        return "image '" + path + "': cannot rename into place (" + ec.message() + ")";
    }
    return {};
}

} // namespace dermis
