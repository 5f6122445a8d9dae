// Parameters as canonical strings, for the content hashes (core/content_hash.h) that let a
// re-run skip work whose inputs and parameters have not changed.
#pragma once

#include "core/content_hash.h"

#include <string>

namespace dermis {

// A float as the canonical parameter strings write it (round-trips a float exactly).
std::string canonicalNumber(double v);

} // namespace dermis
