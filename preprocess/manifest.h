// The JSON record a preprocessing run leaves beside its outputs: what it was
// asked (parameters), what it read (inputs), what it wrote (outputs), what it
// measured (statistics) and how long it took. Its content hash lets a re-run
// with the same inputs and parameters skip the work.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace dermis {

// Bump when a change to the algorithms changes the outputs, so old manifests stop matching.
constexpr const char* kPreprocessAlgorithmVersion = "1";

struct ManifestFile {
    std::string role;     // "cross_c", "normal_r", ...
    std::string path;     // inputs: as given; outputs: relative to the manifest's folder
    std::string encoding; // outputs: "float", "0.5n+0.5 uint16", "sRGB uint16"; inputs: ""
};

struct Manifest {
    std::string command; // "photometric", "synthesize", "fuse"
    std::string hash;    // of the algorithm version, command, parameters and input bytes
    std::vector<std::pair<std::string, std::string>> parameters; // canonical, in hash order
    std::vector<ManifestFile> inputs, outputs;
    std::vector<std::pair<std::string, double>> statistics;
    std::vector<std::pair<std::string, double>> timingsSeconds;
};

// Written atomically (temporary file, then rename). "" or a one-line error.
std::string writeManifest(const std::string& path, const Manifest& manifest);
// "" or a one-line error.
std::string readManifest(const std::string& path, Manifest& out);

// True when `path` holds a manifest with this hash whose outputs all exist.
bool manifestUpToDate(const std::string& path, const std::string& hash);

// Writes text atomically, as writeImageAtomic does for images. "" or a one-line error.
std::string writeTextAtomic(const std::string& path, const std::string& text);

} // namespace dermis
