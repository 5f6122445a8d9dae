// Shared fixtures of the preprocessor tests: temporary folders, analytic
// captures of Lambertian and mirror surfaces, field comparisons.
#pragma once

#include "core/image.h"
#include "preprocess/imageset.h"
#include "preprocess/normalmap.h"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <string>
#include <unistd.h>

namespace dermis::test {

namespace fs = std::filesystem;

// A fresh folder under the system's temporary directory, removed afterwards.
class TempDir {
  public:
    TempDir() {
        static std::atomic<int> counter{0};
        const auto stamp = std::chrono::steady_clock::now().time_since_epoch().count();
        path_ = fs::temp_directory_path() /
                ("dermis-preprocess-test-" + std::to_string(getpid()) + "-" +
                 std::to_string(counter++) + "-" + std::to_string(stamp));
        fs::create_directories(path_);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    std::string path() const { return path_.string(); }
    std::string operator/(const std::string& name) const { return (path_ / name).string(); }

  private:
    fs::path path_;
};

// Regular files in a folder (0 when it does not exist).
inline int countFiles(const std::string& dir) {
    std::error_code ec;
    if (!fs::exists(dir, ec)) return 0;
    int n = 0;
    for (const auto& e : fs::recursive_directory_iterator(dir, ec))
        n += e.is_regular_file(ec);
    return n;
}

inline bool hasNonFinite(const Image& img) {
    for (float v : img.pixels)
        if (!std::isfinite(v)) return true;
    return false;
}

// Radiance of a Lambertian surface (albedo rho, unit normal n) lit by the
// distant environment P(w) = 1 (pattern C) or (w_i + 1) / 2 (patterns X, Y, Z):
// rho / pi times the irradiance E_c = pi, E_i = pi / 2 + (pi / 3) n_i.
inline RGB lambertianRadiance(const Vec3& n, const RGB& rho, int pattern) {
    if (pattern == kPatternC) return rho;
    return rho * (0.5f + n[pattern - 1] / 3.0f);
}

// Radiance of a mirror of reflectance rhoS with reflection vector r: the
// pattern's value in direction r.
inline RGB mirrorRadiance(const Vec3& r, const RGB& rhoS, int pattern) {
    if (pattern == kPatternC) return rhoS;
    return rhoS * (0.5f * (r[pattern - 1] + 1.0f));
}

// A capture of a w x h image whose per-pixel normal, albedo (and optional
// specular reflection vector and reflectance) come from callbacks; pixels
// where `normal` returns false are black.
struct SceneFns {
    std::function<bool(int, int, Vec3&)> normal;
    std::function<RGB(int, int)> albedo;
    std::function<bool(int, int, Vec3&, RGB&)> specular; // may be empty
};

inline ImageSet renderCapture(int w, int h, const SceneFns& fns) {
    ImageSet set;
    const bool spec = bool(fns.specular);
    for (int p = 0; p < kPatternCount; ++p) {
        set.cross[p] = Image(w, h, 3);
        if (spec) set.parallel[p] = Image(w, h, 3);
    }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            Vec3 n;
            if (!fns.normal(x, y, n)) continue;
            const RGB rho = fns.albedo(x, y);
            Vec3 r(0);
            RGB rhoS(0);
            const bool hasSpec = spec && fns.specular(x, y, r, rhoS);
            for (int p = 0; p < kPatternCount; ++p) {
                const RGB d = lambertianRadiance(n, rho, p);
                set.cross[p].setRgb(x, y, d);
                if (spec)
                    set.parallel[p].setRgb(x, y,
                                           d + (hasSpec ? mirrorRadiance(r, rhoS, p) : RGB(0)));
            }
        }
    return set;
}

// Orthographic view of a unit sphere filling the image; y up, z towards the camera.
inline bool sphereNormal(int x, int y, int w, int h, Vec3& n) {
    const float u = (x + 0.5f) / w * 2.0f - 1.0f, v = 1.0f - (y + 0.5f) / h * 2.0f;
    const float r2 = u * u + v * v;
    if (r2 >= 1.0f) return false;
    n = Vec3(u, v, std::sqrt(1.0f - r2));
    return true;
}

// A plane z = 0 with bumps z = a sin(2 pi x / p) cos(2 pi y / p) (units of texels).
inline Vec3 bumpyPlaneNormal(float x, float y, float a, float period) {
    const float k = 2.0f * kPi / period;
    const float hx = a * k * std::cos(k * x) * std::cos(k * y);
    const float hy = -a * k * std::sin(k * x) * std::sin(k * y);
    return glm::normalize(Vec3(-hx, -hy, 1.0f));
}

// Writes every image of a set as <stem>.exr (float) into `dir`.
inline void writeCapture(const ImageSet& set, const std::string& dir) {
    for (int p = 0; p < kPatternCount; ++p) {
        ASSERT_EQ(writeImageAtomic(dir + "/cross_" + kPatternNames[p] + ".exr", set.cross[p]), "");
        if (set.hasParallel()) {
            ASSERT_EQ(
                writeImageAtomic(dir + "/parallel_" + kPatternNames[p] + ".exr", set.parallel[p]),
                "");
        }
    }
}

// Mean and max angle (degrees) between a field and a reference over a pixel predicate.
struct AngleStats {
    double mean = 0, max = 0;
    size_t count = 0;
};
inline AngleStats compareFields(const Image& a, const std::function<bool(int, int, Vec3&)>& truth) {
    AngleStats s;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            Vec3 t;
            if (!truth(x, y, t)) continue;
            const double d = angleDeg(glm::normalize(a.rgb(x, y)), t);
            s.mean += d;
            s.max = std::max(s.max, d);
            ++s.count;
        }
    if (s.count) s.mean /= double(s.count);
    return s;
}

} // namespace dermis::test
