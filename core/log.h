// Engine diagnostics. The engine never prints: it hands messages to a sink that
// the front end installs (stderr for the CLI, TF_WARN for the Hydra plugin).
#pragma once

#include <functional>
#include <string>

namespace dermis {

enum class LogLevel { Debug, Info, Warning, Error };

using LogSink = std::function<void(LogLevel, const std::string&)>;

void setLogSink(LogSink sink);
void logMessage(LogLevel level, const std::string& message);
// Logs a message only the first time `key` is seen (per process), so that a bad
// primitive is reported once and not once per ray.
void logOnce(LogLevel level, const std::string& key, const std::string& message);
// Number of warnings and errors logged so far (tests use this).
int warningCount();
void resetLogOnce();

// printf into a string, of any length (messages, reports, debug logs).
std::string fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));

inline void logInfo(const std::string& m) {
    logMessage(LogLevel::Info, m);
}
inline void logWarning(const std::string& m) {
    logMessage(LogLevel::Warning, m);
}
inline void logError(const std::string& m) {
    logMessage(LogLevel::Error, m);
}

} // namespace dermis
