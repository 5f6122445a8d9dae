#include "log.h"

#include <atomic>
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

} // namespace dermis
