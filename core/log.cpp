#include "log.h"

#include <algorithm>
#include <atomic>
#include <cstdarg>
#include <cstdio>
#include <mutex>
#include <unordered_set>

namespace dermis {
namespace {
std::mutex gMutex;
LogSink gSink;
std::unordered_set<std::string> gSeen;
std::atomic<int> gWarnings{0};

void defaultSink(LogLevel level, const std::string& m) {
    if (level == LogLevel::Debug) return;
    const char* prefix = level == LogLevel::Error     ? "dermis: error: "
                         : level == LogLevel::Warning ? "dermis: warning: "
                                                      : "dermis: ";
    std::fprintf(stderr, "%s%s\n", prefix, m.c_str());
}
} // namespace

void setLogSink(LogSink sink) {
    std::lock_guard<std::mutex> lock(gMutex);
    gSink = std::move(sink);
}

void logMessage(LogLevel level, const std::string& message) {
    if (level >= LogLevel::Warning) ++gWarnings;
    std::lock_guard<std::mutex> lock(gMutex);
    if (gSink)
        gSink(level, message);
    else
        defaultSink(level, message);
}

void logOnce(LogLevel level, const std::string& key, const std::string& message) {
    {
        std::lock_guard<std::mutex> lock(gMutex);
        if (!gSeen.insert(key).second) return;
    }
    logMessage(level, message);
}

int warningCount() {
    return gWarnings.load();
}

void resetLogOnce() {
    std::lock_guard<std::mutex> lock(gMutex);
    gSeen.clear();
}

std::string fmt(const char* format, ...) {
    va_list ap, again;
    va_start(ap, format);
    va_copy(again, ap);
    const int n = std::vsnprintf(nullptr, 0, format, ap);
    va_end(ap);
    std::string out(size_t(std::max(n, 0)), '\0');
    if (n > 0) std::vsnprintf(out.data(), out.size() + 1, format, again);
    va_end(again);
    return out;
}

} // namespace dermis
