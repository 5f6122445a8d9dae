// Content hashes that let a re-run skip work whose inputs and parameters have
// not changed. FNV-1a 64-bit: not cryptographic, only a change detector.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace dermis {

class ContentHash {
  public:
    void addBytes(const void* data, size_t size);
    // Length-prefixed, so that ("ab", "c") and ("a", "bc") differ.
    void addString(const std::string& s);
    // Hashes the file's bytes (and their count). "" or a one-line error.
    std::string addFile(const std::string& path);
    uint64_t value() const { return h_; }
    std::string hex() const; // "fnv1a64:" and 16 hex digits

  private:
    uint64_t h_ = 14695981039346656037ull;
};

// A float as the canonical parameter strings write it (round-trips a float exactly).
std::string canonicalNumber(double v);

} // namespace dermis
