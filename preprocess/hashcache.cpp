#include "hashcache.h"

#include <cmath>
#include <cstdio>

namespace dermis {

std::string canonicalNumber(double v) {
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    if (std::isnan(v)) return "nan";
    char buf[40];
    std::snprintf(buf, sizeof(buf), "%.9g", v);
    return buf;
}

} // namespace dermis
