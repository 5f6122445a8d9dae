// Normal maps and chart maps as the preprocessor sees them, and their files.
// A normal map is a 3-channel dermis::Image of unit vectors; a texel whose
// vector is zero, too short or not finite is a hole. Float files hold the
// vectors as they are; 8/16-bit files hold 0.5 n + 0.5 (and are never
// colour-converted: normals are data).
#pragma once

#include "core/image.h"
#include "core/math.h"

#include <string>
#include <vector>

namespace dermis {

// What a texel falls back to when nothing better is known: "flat" in tangent space.
inline Vec3 defaultNormal() {
    return Vec3(0, 0, 1);
}

// A texel of a sanitised field (see sanitizeNormals) is valid when it has unit length.
inline bool isValidNormal(const Vec3& n) {
    return isFinite(n) && glm::dot(n, n) > 0.25f;
}

// Unit copy of a normal field: vectors shorter than 0.1 or not finite become
// (0,0,0) (holes), the rest are normalised. Only the first 3 channels are kept.
Image sanitizeNormals(const Image& raw);

// Mean angle (degrees) between two sanitised fields over texels valid in both
// (and where `mask`, if given, is non-zero). 0 when no texel qualifies.
double meanAngleDeg(const Image& a, const Image& b, const std::vector<uint8_t>* mask = nullptr);

// Re-expresses normals given in the images' frame in the per-texel tangent
// frame built from a geometric normal and a tangent in that same frame
// (Gram-Schmidt; bitangent = sign * n x t, sign from a 4th tangent channel if
// present, else +1). Texels without a usable frame or normal get (0,0,1).
Image toTangentSpace(const Image& normals, const Image& frameNormals, const Image& frameTangents);

// Per-texel chart id of a texture atlas; -1 marks texels that belong to no chart.
struct ChartMap {
    int width = 0;
    int height = 0;
    std::vector<int> ids;
    bool empty() const { return ids.empty(); }
    int at(int x, int y) const { return ids[size_t(y) * size_t(width) + size_t(x)]; }
};

// 1 for texels inside a chart (all of them when `charts` is null), 0 for empty ones.
std::vector<uint8_t> chartMask(const ChartMap* charts, int width, int height);

// What an empty texel keeps: its own value, made finite.
inline Vec3 passThroughNormal(const Vec3& raw) {
    return isFinite(raw) ? raw : defaultNormal();
}

// Reads a normal map (>= 3 channels) and decodes 0.5 n + 0.5 for integer
// files. Returns the vectors as decoded, not yet sanitised. "" or a one-line error.
std::string loadNormalMap(const std::string& path, Image& out);

// Reads a chart map from the first channel. Float files: the value rounded,
// negative = empty. 8/16-bit files: the integer code, 0 = empty (an integer
// file cannot hold -1). "" or a one-line error.
std::string loadChartMap(const std::string& path, ChartMap& out);

// Writes a normal map: float EXR, or 16-bit PNG encoded 0.5 n + 0.5.
std::string writeNormalMap(const std::string& path, const Image& normals, bool png16);

// Writes scene-linear colour: float EXR, or 16-bit sRGB-encoded PNG (values clamped to [0,1]).
std::string writeColorMap(const std::string& path, const Image& linear, bool png16);

} // namespace dermis
