// Captures the engine's log lines (core/log.h) while alive, for tests of messages.
#pragma once

#include "core/log.h"

#include <string>
#include <vector>

namespace dermis::test {

struct LogCapture {
    std::vector<std::string> lines;
    LogCapture() {
        setLogSink([this](LogLevel, const std::string& m) { lines.push_back(m); });
    }
    ~LogCapture() { setLogSink({}); }
    LogCapture(const LogCapture&) = delete;
    LogCapture& operator=(const LogCapture&) = delete;
    bool contains(const std::string& s) const {
        for (const std::string& l : lines)
            if (l.find(s) != std::string::npos) return true;
        return false;
    }
};

} // namespace dermis::test
