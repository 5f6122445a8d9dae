// The preprocess tool's image-set loader and the photometric computation on arbitrary files.
//
// Input layout: byte 0 picks how many images there are (4 cross, then parallel_c..z, then
// view: 4 to 9), byte 1 the colour space and byte 2 the photometric parameters' variant; then
// per image one byte for the extension (png, exr or tif) and two for its length (0: the same
// bytes as the image before, so that a seed needs only one real image); then the files' bytes
// one after the other (the last image takes whatever is left).
#include "fuzz_common.h"

#include "preprocess/imageset.h"
#include "preprocess/photometric.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>

using namespace dermis;
using fuzz::ByteReader;

namespace {

const char* const kRoles[9] = {"cross_c",    "cross_x",    "cross_y",    "cross_z", "parallel_c",
                               "parallel_x", "parallel_y", "parallel_z", "view"};
const char* const kExtensions[3] = {".png", ".exr", ".tif"};
const char* const kColorSpaces[4] = {"", "sRGB", "raw", "no such colour space"};

void checkImage(const Image& img, const char* what, bool mustExist) {
    if (img.empty()) {
        if (mustExist) fuzz::fail(std::string(what) + ": missing from a successful result");
        return;
    }
    if (img.pixels.size() != size_t(img.width) * img.height * img.channels)
        fuzz::fail(std::string(what) + ": pixel count does not match the size");
    for (float v : img.pixels)
        if (!std::isfinite(v)) fuzz::fail(std::string(what) + ": a non-finite value");
}

} // namespace

int dermisFuzzOneImageset(const uint8_t* data, size_t size) {
    fuzz::init();
    ByteReader in(data, size);
    const int count = 4 + in.u8() % 6;
    const std::string colorSpace = kColorSpaces[in.u8() % 4];
    const uint8_t paramSel = in.u8();
    struct File {
        std::string ext;
        size_t length;
    };
    std::vector<File> files(count);
    for (File& f : files) {
        f.ext = kExtensions[in.u8() % 3];
        f.length = in.u16();
    }
    size_t restSize = 0;
    const uint8_t* rest = in.rest(&restSize);

    namespace fs = std::filesystem;
    const std::string dir = fuzz::scratchDir() + "/imageset";
    std::error_code ec;
    fs::remove_all(dir, ec);
    fs::create_directories(dir, ec);
    size_t offset = 0, prevOffset = 0, prevLength = 0;
    for (int i = 0; i < count; ++i) {
        size_t begin = offset, length = files[i].length;
        if (length == 0 && i > 0) {
            begin = prevOffset;
            length = prevLength;
        } else {
            if (i == count - 1) length = restSize - std::min(offset, restSize);
            begin = std::min(offset, restSize);
            length = std::min(length, restSize - begin);
            offset = begin + length;
        }
        prevOffset = begin;
        prevLength = length;
        const std::string path = dir + "/" + kRoles[i] + files[i].ext;
        if (FILE* f = std::fopen(path.c_str(), "wb")) {
            if (length) std::fwrite(rest + begin, 1, length, f);
            std::fclose(f);
        }
    }

    std::vector<std::string> errors;
    const ImageSetPaths paths = findImageSet(dir, errors);
    ImageSet set;
    const bool loaded = loadImageSet(paths, colorSpace, set, errors);
    // DERMIS_FUZZ_VERBOSE=1: what became of the input (for writing seeds and reading findings).
    static const bool verbose = std::getenv("DERMIS_FUZZ_VERBOSE") != nullptr;
    if (verbose) {
        std::fprintf(stderr, "imageset: %d files, colour space '%s': %s %dx%d\n", count,
                     colorSpace.c_str(), loaded ? "loaded" : "refused", set.width(), set.height());
        for (const std::string& e : errors)
            std::fprintf(stderr, "  %s\n", e.c_str());
    }
    if (loaded) {
        for (int p = 0; p < kPatternCount; ++p) {
            if (set.cross[p].empty()) fuzz::fail("a loaded set misses a cross-polarised image");
            if (set.cross[p].width != set.width() || set.cross[p].height != set.height())
                fuzz::fail("a loaded set has images of different sizes");
        }
        PhotometricParams params;
        switch (paramSel % 6) {
        case 0:
            break;
        case 1:
            params.clipLevel = 1.0f;
            break;
        case 2:
            params.darkThreshold = 0.0f;
            break;
        case 3:
            params.view = glm::normalize(Vec3(1, 2, 3));
            break;
        case 4:
            params.robustPercentile = 1.0f;
            break;
        default:
            params.darkThreshold = -1.0f;
            break; // invalid: must be refused
        }
        PhotometricResult res;
        const bool computed = computePhotometricNormals(set, params, res, errors);
        if (verbose)
            std::fprintf(stderr, "imageset: photometric %s, masked R %.3f spec %.3f\n",
                         computed ? "computed" : "refused", res.maskedFraction[0],
                         res.maskedFraction[3]);
        if (computed) {
            for (int k = 0; k < 3; ++k)
                checkImage(res.diffuseNormal[k], "diffuse normal", true);
            checkImage(res.diffuseAlbedo, "diffuse albedo", true);
            checkImage(res.measured, "measured mask", true);
            checkImage(res.specularNormal, "specular normal", set.hasParallel());
            checkImage(res.specularAlbedo, "specular albedo", set.hasParallel());
            for (double a : {res.angleRG, res.angleGB, res.angleRB, res.angleToSpecular[0],
                             res.angleToSpecular[1], res.angleToSpecular[2], res.maskedFraction[0],
                             res.maskedFraction[3]})
                if (!std::isfinite(a)) fuzz::fail("a non-finite statistic");
        } else if (paramSel % 6 != 5 && errors.empty()) {
            fuzz::fail("the photometric computation failed without saying why");
        }
    }
    fuzz::endInput();
    return 0;
}
