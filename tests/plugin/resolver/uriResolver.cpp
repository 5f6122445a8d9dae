// A URI resolver for the plugin tests, as a pipeline's own resolver is: "dermistest:NAME" is no
// file path; it names the file NAME in $DERMIS_TEST_ASSET_DIR, and its assets give neither a
// buffer nor a timestamp, so that the delegate must read them piece by piece and name their
// local copies by content.
#include "pxr/pxr.h"

#include "pxr/base/tf/getenv.h"
#include "pxr/base/tf/stringUtils.h"
#include "pxr/usd/ar/asset.h"
#include "pxr/usd/ar/defineResolver.h"
#include "pxr/usd/ar/resolver.h"

#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

PXR_NAMESPACE_USING_DIRECTIVE

namespace {

const char* const kScheme = "dermistest:";

class BytesAsset final : public ArAsset {
  public:
    explicit BytesAsset(std::vector<char> bytes) : _bytes(std::move(bytes)) {}
    size_t GetSize() const override { return _bytes.size(); }
    std::shared_ptr<const char> GetBuffer() const override { return nullptr; }
    // Like a USDZ member: no partial reads past the end.
    size_t Read(void* buffer, size_t count, size_t offset) const override {
        if (offset + count > _bytes.size()) return 0;
        std::memcpy(buffer, _bytes.data() + offset, count);
        return count;
    }
    std::pair<FILE*, size_t> GetFileUnsafe() const override { return {nullptr, 0}; }

  private:
    std::vector<char> _bytes;
};

} // namespace

class DermisTestUriResolver final : public ArResolver {
  protected:
    std::string _CreateIdentifier(const std::string& assetPath,
                                  const ArResolvedPath&) const override {
        return assetPath;
    }
    std::string _CreateIdentifierForNewAsset(const std::string& assetPath,
                                             const ArResolvedPath&) const override {
        return assetPath;
    }
    ArResolvedPath _Resolve(const std::string& assetPath) const override {
        return TfStringStartsWith(assetPath, kScheme) ? ArResolvedPath(assetPath)
                                                      : ArResolvedPath();
    }
    ArResolvedPath _ResolveForNewAsset(const std::string& assetPath) const override {
        return _Resolve(assetPath);
    }
    ArTimestamp _GetModificationTimestamp(const std::string&,
                                          const ArResolvedPath&) const override {
        return ArTimestamp(); // invalid: the resolver cannot say
    }
    std::shared_ptr<ArAsset> _OpenAsset(const ArResolvedPath& resolved) const override {
        const std::string& uri = resolved.GetPathString();
        if (!TfStringStartsWith(uri, kScheme)) return nullptr;
        std::ifstream in(TfGetenv("DERMIS_TEST_ASSET_DIR") + "/" + uri.substr(strlen(kScheme)),
                         std::ios::binary);
        if (!in) return nullptr;
        return std::make_shared<BytesAsset>(
            std::vector<char>(std::istreambuf_iterator<char>(in), {}));
    }
    std::shared_ptr<ArWritableAsset> _OpenAssetForWrite(const ArResolvedPath&,
                                                        WriteMode) const override {
        return nullptr;
    }
};

AR_DEFINE_RESOLVER(DermisTestUriResolver, ArResolver);
