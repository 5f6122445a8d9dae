// Shared by the fuzz targets and by their replay test (tests/fuzz_regressions): the entry
// points, quiet logging, a scratch folder per process, and a reader that turns fuzz bytes into
// values.
#pragma once

#include "core/math.h"

#include <cstddef>
#include <cstdint>
#include <string>

// One input each; 0 always (libFuzzer's convention). A finding aborts the process.
int dermisFuzzOneGltf(const uint8_t* data, size_t size);
int dermisFuzzOneImageset(const uint8_t* data, size_t size);
int dermisFuzzOneScene(const uint8_t* data, size_t size);
int dermisFuzzOneTranslate(const uint8_t* data, size_t size); // plugin/translate.h

namespace dermis {
struct TriMesh;
}

namespace dermis::fuzz {

// Once per process (later calls do nothing): a log sink that drops every message, a scratch
// folder of this process's own (removed at exit), the texture cache inside it, the project's
// OCIO config, and TBB limited to one thread.
void init();
const std::string& scratchDir();
// After each input: forgets the logOnce keys (they would pile up over millions of inputs).
void endInput();

// Reports a finding and aborts, so that libFuzzer (or the replay test) sees it.
[[noreturn]] void fail(const std::string& what);

// What buildTriMesh promises whatever its input: indices in range, per-corner unit normals and
// finite tangents, uvs per corner or none, a source face per triangle. Fails otherwise.
void checkTriMesh(const TriMesh& mesh, const std::string& name);

// Reads values from the fuzz input; past the end everything reads as zero bytes.
class ByteReader {
  public:
    ByteReader(const uint8_t* data, size_t size) : data_(data), size_(size) {}
    size_t remaining() const { return pos_ < size_ ? size_ - pos_ : 0; }
    uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
    uint16_t u16() { return uint16_t(u8() | (u8() << 8)); }
    uint32_t u32() { return uint32_t(u16()) | (uint32_t(u16()) << 16); }
    float rawFloat() { return bitsToFloat(u32()); }
    // In [0, 1].
    float unit() { return u8() / 255.0f; }
    // A coordinate biased towards what breaks geometry code: one selector byte picks a special
    // value (0, -0, +-1, NaN, +-Inf, +-FLT_MAX, FLT_MIN, denormals, +-1e30, 1e-30, 1e19), a
    // point of a coarse grid in [-5.5, 5.5] (coincident, collinear, coplanar points), or raw
    // float bits from the next 4 bytes.
    float coord();
    Vec3 vec3() {
        const float x = coord(), y = coord();
        return Vec3(x, y, coord());
    }
    // An index for an array of n elements: mostly in range, sometimes -1, n, INT_MIN, INT_MAX
    // or raw.
    int index(int n);
    // The bytes left, consumed.
    const uint8_t* rest(size_t* size) {
        *size = remaining();
        const uint8_t* p = data_ + (pos_ < size_ ? pos_ : size_);
        pos_ = size_;
        return p;
    }

  private:
    const uint8_t* data_;
    size_t size_, pos_ = 0;
};

} // namespace dermis::fuzz
