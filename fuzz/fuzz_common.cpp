#include "fuzz_common.h"

#include "core/image.h"
#include "core/log.h"
#include "render/trimesh.h"

#include <OpenImageIO/imageio.h>
#include <tbb/global_control.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <mutex>
#include <unistd.h>

namespace dermis::fuzz {

namespace fs = std::filesystem;

namespace {
std::string gScratch;

void removeScratch() {
    std::error_code ec;
    if (!gScratch.empty()) fs::remove_all(gScratch, ec);
}
} // namespace

void init() {
    static std::once_flag once;
    std::call_once(once, [] {
        setLogSink([](LogLevel, const std::string&) {});
        gScratch =
            (fs::temp_directory_path() / ("dermis-fuzz-" + std::to_string(::getpid()))).string();
        std::error_code ec;
        fs::remove_all(gScratch, ec);
        fs::create_directories(gScratch, ec);
        std::atexit(removeScratch);
        // Embedded glTF images are written to the texture cache: keep them in the scratch folder.
        setenv("DERMIS_TEXTURE_CACHE", (gScratch + "/texture-cache").c_str(), 1);
        // Images over 64 MB are refused: a header may claim any size, and what the fuzzer
        // should explore is the refusal, not gigabyte allocations (libFuzzer's malloc limit).
        setImageMemoryLimit(size_t(64) << 20);
        // The project's own colour config, whatever the environment says.
        unsetenv("OCIO");
#ifdef DERMIS_OCIO_CONFIG_PATH
        setenv("DERMIS_OCIO_CONFIG", DERMIS_OCIO_CONFIG_PATH, 0);
#endif
        // A file is read by the reader its extension names (png, exr, tif: what fuzz_imageset
        // writes), not by every OIIO reader in turn: the others (LibRaw, FFmpeg, ...) are not
        // this project's code, and trying them all costs ~0.2 s per unreadable file.
        OIIO::attribute("try_all_readers", 0);
        // One worker: the fuzzer runs one input at a time on a shared machine.
        static tbb::global_control oneThread(tbb::global_control::max_allowed_parallelism, 1);
    });
}

const std::string& scratchDir() {
    init();
    return gScratch;
}

void endInput() {
    resetLogOnce();
}

void fail(const std::string& what) {
    std::fprintf(stderr, "dermis fuzz finding: %s\n", what.c_str());
    std::fflush(stderr);
    std::abort();
}

void checkTriMesh(const TriMesh& t, const std::string& name) {
    if (t.indices.size() % 3) fail("mesh '" + name + "': index count not a multiple of 3");
    for (uint32_t i : t.indices)
        if (i >= t.positions.size()) fail("mesh '" + name + "': index past the vertices");
    if (t.normals.size() != t.indices.size() || t.tangents.size() != t.indices.size())
        fail("mesh '" + name + "': normals or tangents not per corner");
    if (!t.uvs.empty() && t.uvs.size() != t.indices.size())
        fail("mesh '" + name + "': uvs not per corner");
    if (t.sourceFace.size() != t.triangleCount())
        fail("mesh '" + name + "': no source face per triangle");
    for (const PrimvarChannel& ch : t.primvars) {
        if (ch.corners.size() != t.indices.size())
            fail("mesh '" + name + "': a primvar not per corner");
        for (const Vec4& v : ch.corners)
            if (!isFinite(v)) fail("mesh '" + name + "': a non-finite primvar value");
    }
    for (const Vec3& n : t.normals)
        if (!isFinite(n) || std::abs(glm::length(n) - 1.0f) > 1e-3f)
            fail("mesh '" + name + "': a shading normal is not a unit vector");
    for (const Vec4& tg : t.tangents)
        if (!isFinite(Vec3(tg)) || !std::isfinite(tg.w))
            fail("mesh '" + name + "': a non-finite tangent");
}

float ByteReader::coord() {
    static const float special[16] = {0.0f,
                                      -0.0f,
                                      1.0f,
                                      -1.0f,
                                      std::numeric_limits<float>::quiet_NaN(),
                                      kInfinity,
                                      -kInfinity,
                                      std::numeric_limits<float>::max(),
                                      -std::numeric_limits<float>::max(),
                                      std::numeric_limits<float>::min(),
                                      std::numeric_limits<float>::denorm_min(),
                                      -std::numeric_limits<float>::denorm_min(),
                                      1e30f,
                                      -1e30f,
                                      1e-30f,
                                      1e19f};
    const uint8_t k = u8();
    if (k < 16) return special[k];
    if (k < 192) return (int(k) - 104) / 16.0f;
    return rawFloat();
}

int ByteReader::index(int n) {
    const uint8_t k = u8();
    if (k < 240) return n > 0 ? k % n : k;
    switch (k) {
    case 240:
        return -1;
    case 241:
        return n;
    case 242:
        return n + 1;
    case 243:
        return std::numeric_limits<int>::max();
    case 244:
        return std::numeric_limits<int>::min();
    case 245:
        return -2;
    default:
        return int(u32());
    }
}

} // namespace dermis::fuzz
