#include "assetFile.h"

#include "core/content_hash.h"
#include "shading/texture.h"

#include "pxr/base/tf/stringUtils.h"
#include "pxr/usd/ar/asset.h"
#include "pxr/usd/ar/packageUtils.h"
#include "pxr/usd/ar/resolvedPath.h"
#include "pxr/usd/ar/resolver.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

PXR_NAMESPACE_OPEN_SCOPE

namespace HdDermis {

namespace {
// Larger assets are not copied: no texture the engine reads is that big (its own limits on
// image sizes apply to the copy as to any file).
constexpr size_t kMaxAssetBytes = size_t(4) << 30;
} // namespace

std::string LocalAssetFile(const std::string& authored, const std::string& resolved,
                           std::string* error) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (resolved.empty()) return {};
    if (!ArIsPackageRelativePath(resolved) && fs::is_regular_file(resolved, ec)) return resolved;

    ArResolver& resolver = ArGetResolver();
    const ArResolvedPath path(resolved);
    const std::shared_ptr<ArAsset> asset = resolver.OpenAsset(path);
    if (!asset) {
        *error = "the asset resolver cannot open it";
        return {};
    }
    const size_t size = asset->GetSize();
    if (size == 0 || size > kMaxAssetBytes) {
        *error = size == 0 ? "the asset is empty" : "the asset is over 4 GiB";
        return {};
    }
    // The bytes: mapped (files, USDZ members: no copy) or read in pieces (USDZ members refuse
    // reads past their end, so never ask for more than is left).
    std::shared_ptr<const char> mapped = asset->GetBuffer();
    std::vector<char> copy;
    if (!mapped) {
        copy.resize(size);
        for (size_t at = 0; at < size;) {
            const size_t n =
                asset->Read(copy.data() + at, std::min<size_t>(size - at, 1 << 20), at);
            if (n == 0) {
                *error = "reading it through the asset resolver failed";
                return {};
            }
            at += n;
        }
    }
    const char* bytes = mapped ? mapped.get() : copy.data();

    dermis::ContentHash version;
    version.addString(resolved);
    version.addBytes(&size, sizeof(size));
    const ArTimestamp stamp =
        resolver.GetModificationTimestamp(authored.empty() ? resolved : authored, path);
    if (stamp.IsValid()) {
        const double t = stamp.GetTime();
        version.addBytes(&t, sizeof(t));
    } else {
        version.addBytes(bytes, size);
    }
    const std::string inner = ArIsPackageRelativePath(resolved)
                                  ? ArSplitPackageRelativePathInner(resolved).second
                                  : resolved;
    const std::string ext = TfStringToLowerAscii(resolver.GetExtension(resolved));
    char name[32];
    std::snprintf(name, sizeof name, "-%016llx.", (unsigned long long)version.value());
    const fs::path dir = fs::path(dermis::TextureStore::cacheDirectory()) / "assets";
    const fs::path out = dir / (fs::path(inner).stem().string() + name + ext);
    if (fs::is_regular_file(out, ec) && fs::file_size(out, ec) == size) return out.string();

    fs::create_directories(dir, ec);
    // Written beside its final name, then renamed: a reader never sees half a file, and two
    // processes writing the same asset write the same bytes.
    const fs::path tmp = out.string() + ".tmp-" + std::to_string(::getpid());
    {
        std::ofstream f(tmp, std::ios::binary);
        f.write(bytes, std::streamsize(size));
        if (!f) {
            fs::remove(tmp, ec);
            *error = "cannot write its local copy '" + tmp.string() + "'";
            return {};
        }
    }
    fs::rename(tmp, out, ec);
    if (ec) {
        fs::remove(tmp, ec);
        *error = "cannot write its local copy '" + out.string() + "'";
        return {};
    }
    return out.string();
}

} // namespace HdDermis

PXR_NAMESPACE_CLOSE_SCOPE
