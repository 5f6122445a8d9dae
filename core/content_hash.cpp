#include "content_hash.h"

#include <cstdio>
#include <fstream>
#include <vector>

namespace dermis {

void ContentHash::addBytes(const void* data, size_t size) {
    const unsigned char* p = static_cast<const unsigned char*>(data);
    uint64_t h = h_;
    for (size_t i = 0; i < size; ++i) {
        h ^= p[i];
        h *= 1099511628211ull;
    }
    h_ = h;
}

void ContentHash::addString(const std::string& s) {
    const uint64_t n = s.size();
    addBytes(&n, sizeof(n));
    addBytes(s.data(), s.size());
}

std::string ContentHash::addFile(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) return "file '" + path + "': cannot open for hashing";
    std::vector<char> buffer(size_t(1) << 20);
    uint64_t total = 0;
    while (in) {
        in.read(buffer.data(), std::streamsize(buffer.size()));
        const std::streamsize got = in.gcount();
        if (got <= 0) break;
        addBytes(buffer.data(), size_t(got));
        total += uint64_t(got);
    }
    if (in.bad()) return "file '" + path + "': read error while hashing";
    addBytes(&total, sizeof(total));
    return {};
}

std::string ContentHash::hex() const {
    char buf[32];
    std::snprintf(buf, sizeof(buf), "fnv1a64:%016llx", static_cast<unsigned long long>(h_));
    return buf;
}

} // namespace dermis
