#include "manifest.h"

#include "core/image.h"

#include <nlohmann/json.hpp>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace dermis {

namespace fs = std::filesystem;

std::string writeTextAtomic(const std::string& path, const std::string& text) {
    return writeFileAtomic(path, [&](const std::string& tmp) -> std::string {
        std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
        out << text;
        out.close();
        return out ? std::string() : "file '" + path + "': write failed";
    });
}

namespace {

using ojson = nlohmann::ordered_json;

ojson filesToJson(const std::vector<ManifestFile>& files) {
    ojson a = ojson::array();
    for (const ManifestFile& f : files) {
        ojson e = {{"role", f.role}, {"path", f.path}};
        if (!f.encoding.empty()) e["encoding"] = f.encoding;
        a.push_back(e);
    }
    return a;
}

// Keeps insertion order; non-finite numbers become null (JSON has no NaN).
ojson numbersToJson(const std::vector<std::pair<std::string, double>>& values) {
    ojson o = ojson::object();
    for (const auto& [k, v] : values)
        o[k] = std::isfinite(v) ? ojson(v) : ojson(nullptr);
    return o;
}

} // namespace

std::string writeManifest(const std::string& path, const Manifest& m) {
    ojson j;
    j["tool"] = "dermis-preprocess";
    j["algorithm_version"] = kPreprocessAlgorithmVersion;
    j["command"] = m.command;
    j["hash"] = m.hash;
    ojson params = ojson::object();
    for (const auto& [k, v] : m.parameters)
        params[k] = v;
    j["parameters"] = params;
    j["inputs"] = filesToJson(m.inputs);
    j["outputs"] = filesToJson(m.outputs);
    j["statistics"] = numbersToJson(m.statistics);
    j["timings_s"] = numbersToJson(m.timingsSeconds);
    return writeTextAtomic(path, j.dump(2) + "\n");
}

std::string readManifest(const std::string& path, Manifest& out) {
    std::ifstream in(path);
    if (!in) return "manifest '" + path + "': cannot open";
    try {
        const ojson j = ojson::parse(in);
        Manifest m;
        m.command = j.value("command", "");
        m.hash = j.value("hash", "");
        if (j.contains("parameters"))
            for (const auto& [k, v] : j["parameters"].items())
                m.parameters.emplace_back(k, v.is_string() ? v.get<std::string>() : v.dump());
        for (const char* key : {"inputs", "outputs"}) {
            if (!j.contains(key)) continue;
            auto& files = std::string(key) == "inputs" ? m.inputs : m.outputs;
            for (const auto& e : j[key])
                files.push_back(
                    {e.value("role", ""), e.value("path", ""), e.value("encoding", "")});
        }
        for (const char* key : {"statistics", "timings_s"}) {
            if (!j.contains(key)) continue;
            auto& values = std::string(key) == "statistics" ? m.statistics : m.timingsSeconds;
            for (const auto& [k, v] : j[key].items())
                values.emplace_back(k, v.is_number() ? v.get<double>() : std::nan(""));
        }
        out = std::move(m);
    } catch (const std::exception& e) {
        return "manifest '" + path + "': " + e.what();
    }
    return {};
}

bool manifestUpToDate(const std::string& path, const std::string& hash) {
    std::error_code ec;
    if (!fs::exists(path, ec)) return false;
    Manifest m;
    if (!readManifest(path, m).empty() || m.hash != hash || m.outputs.empty()) return false;
    const fs::path dir = fs::path(path).parent_path();
    for (const ManifestFile& f : m.outputs)
        if (!fs::exists(dir / f.path, ec)) return false;
    return true;
}

} // namespace dermis
