// Progress reports from long preprocessing stages. The library never prints:
// the front end decides (the CLI draws a line when stderr is a terminal).
#pragma once

#include <functional>
#include <string>

namespace dermis {

// `fraction` of `stage` done, in [0, 1].
using ProgressFn = std::function<void(const std::string& stage, double fraction)>;

inline void reportProgress(const ProgressFn& fn, const std::string& stage, double fraction) {
    if (fn) fn(stage, fraction);
}

} // namespace dermis
