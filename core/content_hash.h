// Content hashes: change detectors for files and parameters (a re-run of the preprocessor skips
// work whose inputs have not changed; the plugin names the local copies of resolver assets).
// FNV-1a 64-bit: not cryptographic.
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

} // namespace dermis
