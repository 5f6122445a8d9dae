#include "memory.h"

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace dermis {

namespace {
// A "Name:   123 kB" line of /proc/self/status, in bytes.
size_t statusBytes(const char* field) {
    std::ifstream f("/proc/self/status");
    std::string line;
    while (std::getline(f, line))
        if (line.rfind(field, 0) == 0)
            return size_t(std::strtoull(line.c_str() + std::strlen(field), nullptr, 10)) * 1024;
    return 0;
}
} // namespace

size_t residentBytes() {
    return statusBytes("VmRSS:");
}

size_t peakResidentBytes() {
    return statusBytes("VmHWM:");
}

void resetPeakResident() {
    std::ofstream("/proc/self/clear_refs") << "5";
}

} // namespace dermis
