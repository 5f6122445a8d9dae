// The simulated synthetic route: relief from normals, the random-walk capture of a skin patch
// in texture space, and its agreement with the convolution route.
#include "preprocess/jobs.h"
#include "preprocess/normalmap.h"
#include "preprocess/simulate.h"
#include "preprocess_test_util.h"
#include "render/primitives.h"

#include <nlohmann/json.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>

using namespace dermis;
using namespace dermis::test;

namespace {

// A lattice of round bumps (heights in mm), `period` texels apart, and its exact normals.
struct Relief {
    Image height, normals;
};

Relief bumps(int n, int period, float texelMm, float amplitudeMm) {
    Relief r{Image(n, n, 1), Image(n, n, 3)};
    const float sigma = 0.22f * period; // texels
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const float fx = float(x % period) - 0.5f * (period - 1);
            const float fy = float(y % period) - 0.5f * (period - 1);
            const float g = amplitudeMm * std::exp(-(fx * fx + fy * fy) / (2 * sigma * sigma));
            r.height.pixels[size_t(y) * n + x] = g;
            // dh/dx along columns; y runs up the map, against the rows.
            const float dhdx = -fx / (sigma * sigma) * g / texelMm;
            const float dhdy = fy / (sigma * sigma) * g / texelMm;
            r.normals.setRgb(x, y, glm::normalize(Vec3(-dhdx, -dhdy, 1)));
        }
    return r;
}

double meanTiltDeg(const Image& normals) {
    Image flat(normals.width, normals.height, 3);
    for (int y = 0; y < flat.height; ++y)
        for (int x = 0; x < flat.width; ++x)
            flat.setRgb(x, y, Vec3(0, 0, 1));
    return meanAngleDeg(normals, flat);
}

// How much of the relief's slope a normal map keeps: the least-squares scale a in
// n.xy ~ a * input.xy (1: all of it, 0: flat). Texel noise averages out of it, unlike a tilt.
double slopeKept(const Image& normals, const Image& input) {
    double num = 0, den = 0;
    for (int y = 0; y < input.height; ++y)
        for (int x = 0; x < input.width; ++x) {
            const Vec3 n = glm::normalize(normals.rgb(x, y)), in = input.rgb(x, y);
            num += double(n.x) * in.x + double(n.y) * in.y;
            den += double(in.x) * in.x + double(in.y) * in.y;
        }
    return den > 0 ? num / den : 0;
}

} // namespace

TEST(Simulate, HeightFromNormalsRecoversTheRelief) {
    const float texel = 0.05f;
    const Relief r = bumps(48, 12, texel, 0.05f);
    Image h;
    std::vector<std::string> errors;
    ASSERT_TRUE(heightFromNormals(r.normals, texel, h, errors));
    double mean = 0;
    for (float v : r.height.pixels)
        mean += v;
    mean /= double(r.height.pixels.size());
    double worst = 0;
    for (size_t i = 0; i < h.pixels.size(); ++i)
        worst = std::max(worst, std::abs(double(h.pixels[i]) - (r.height.pixels[i] - mean)));
    std::printf("relief: largest height error %.5f mm of a 0.05 mm bump\n", worst);
    EXPECT_LT(worst, 0.005); // a tenth of the amplitude
}

TEST(Simulate, RefusesBadInput) {
    SimulateResult out;
    std::vector<std::string> errors;
    Image h(8, 8, 1);
    h.pixels[3] = std::nanf("");
    EXPECT_FALSE(simulateCapture(h, SimulateParams(), out, errors));
    ASSERT_FALSE(errors.empty());
    EXPECT_NE(errors[0].find("non-finite"), std::string::npos) << errors[0];
    errors.clear();
    SimulateParams p;
    p.texelMm = -1;
    EXPECT_FALSE(simulateCapture(Image(8, 8, 1), p, out, errors));
    EXPECT_FALSE(errors.empty());
    errors.clear();
    EXPECT_FALSE(heightFromNormals(Image(8, 8, 1), 0.1f, h, errors)); // one channel
    EXPECT_FALSE(errors.empty());
}

// The skin claim measured on the engine's own random walk: light travelling under a bumpy
// patch smooths the red normals most and the blue least; and the convolution route, which
// blurs with a fitted profile instead, comes out close to it.
TEST(Simulate, BumpyPatchRedSmootherThanGreenThanBlueAndAgreesWithConvolution) {
    const float texel = 0.1f;
    const int n = 36;
    const Relief r = bumps(n, 12, texel, 0.12f);
    SimulateParams p;
    p.texelMm = texel;
    p.samplesPerTexel = 512;
    SimulateResult sim;
    std::vector<std::string> errors;
    Image h;
    ASSERT_TRUE(heightFromNormals(r.normals, texel, h, errors));
    ASSERT_TRUE(simulateCapture(h, p, sim, errors)) << (errors.empty() ? "" : errors[0]);
    ChannelNormals conv;
    // The oracle: the same medium's diffusion profile (TECHNIQUE section 3).
    const std::vector<GaussianTerm> profile = measureWalkProfile(p, 200000, errors);
    ASSERT_FALSE(profile.empty());
    ASSERT_TRUE(convolveWithProfile(r.normals, nullptr, texel, profile, conv, errors));
    const double input = meanTiltDeg(r.normals);
    double kept[3], oracle[3], agree[3];
    for (int k = 0; k < 3; ++k) {
        kept[k] = slopeKept(sim.photometric.diffuseNormal[k], r.normals);
        oracle[k] = slopeKept(conv.normal[k], r.normals);
        agree[k] = meanAngleDeg(sim.photometric.diffuseNormal[k], conv.normal[k]);
        std::printf("channel %d: slope kept %.3f simulated, %.3f convolved; simulated vs "
                    "convolved %.2f deg (input tilt %.2f deg)\n",
                    k, kept[k], oracle[k], agree[k], input);
    }
    std::printf("medium rays: %.2f M/s\n", sim.mediumRaysPerSecond * 1e-6);
    EXPECT_LT(kept[0], kept[1]);
    EXPECT_LT(kept[1], kept[2]);
    EXPECT_LT(kept[2], 0.5);
    for (int k = 0; k < 3; ++k) {
        // Measured here: 0.76 to 0.80 of the oracle's slope, 2.6 to 4.4 degrees apart (most of
        // it the simulation's noise at 512 samples).
        EXPECT_NEAR(kept[k] / oracle[k], 1.0, 0.35) << "channel " << k;
        EXPECT_LT(agree[k], 6.0) << "channel " << k;
    }
}

namespace {

// A glTF (.gltf and .bin) of one triangle mesh with normals and uvs.
void writeMeshGltf(const std::string& dir, const MeshDesc& m) {
    std::string bin;
    auto append = [&](const void* p, size_t n) { bin.append(static_cast<const char*>(p), n); };
    append(m.positions.data(), m.positions.size() * sizeof(Vec3));
    append(m.normals.data(), m.normals.size() * sizeof(Vec3));
    append(m.uvs.data(), m.uvs.size() * sizeof(Vec2));
    std::vector<uint32_t> idx(m.faceVertexIndices.begin(), m.faceVertexIndices.end());
    append(idx.data(), idx.size() * 4);
    const size_t n = m.positions.size(), o1 = n * 12, o2 = 2 * n * 12, o3 = o2 + n * 8;
    Vec3 lo(1e30f), hi(-1e30f);
    for (const Vec3& p : m.positions) {
        lo = glm::min(lo, p);
        hi = glm::max(hi, p);
    }
    using nlohmann::json;
    json j;
    j["asset"] = {{"version", "2.0"}};
    j["buffers"] = {{{"byteLength", bin.size()}, {"uri", "mesh.bin"}}};
    j["bufferViews"] = {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", o1}},
                        {{"buffer", 0}, {"byteOffset", o1}, {"byteLength", o1}},
                        {{"buffer", 0}, {"byteOffset", o2}, {"byteLength", n * 8}},
                        {{"buffer", 0}, {"byteOffset", o3}, {"byteLength", idx.size() * 4}}};
    j["accessors"] = {
        {{"bufferView", 0},
         {"componentType", 5126},
         {"count", n},
         {"type", "VEC3"},
         {"min", {lo.x, lo.y, lo.z}},
         {"max", {hi.x, hi.y, hi.z}}},
        {{"bufferView", 1}, {"componentType", 5126}, {"count", n}, {"type", "VEC3"}},
        {{"bufferView", 2}, {"componentType", 5126}, {"count", n}, {"type", "VEC2"}},
        {{"bufferView", 3}, {"componentType", 5125}, {"count", idx.size()}, {"type", "SCALAR"}}};
    json prim;
    prim["attributes"] = {{"POSITION", 0}, {"NORMAL", 1}, {"TEXCOORD_0", 2}};
    prim["indices"] = 3;
    j["meshes"] = {{{"name", m.name}, {"primitives", {prim}}}};
    j["nodes"] = {{{"mesh", 0}}};
    j["scenes"] = {{{"nodes", {0}}}};
    j["scene"] = 0;
    std::ofstream(dir + "/mesh.bin", std::ios::binary) << bin;
    std::ofstream(dir + "/mesh.gltf") << j.dump();
}

} // namespace

// The mesh route on a closed ball of skin, 10 mm across in a scene of metres: every chart texel
// is rendered from outside along its normal, and the per-channel normals come out in tangent
// space close to the ball's own (a smooth ball has no detail for the light to smooth away).
TEST(Simulate, MeshRouteRendersAClosedMeshInItsUvSpace) {
    TempDir tmp;
    MeshDesc ball = makeSphere(0.01f, 48, 24);
    writeMeshGltf(tmp.path(), ball);
    SynthesizeJob job;
    job.route = "simulate";
    job.mesh = tmp / "mesh.gltf";
    job.size = 32;
    job.samplesPerTexel = 256;
    job.outputDir = tmp / "out";
    const JobOutcome r = runSynthesizeJob(job);
    ASSERT_TRUE(r.errors.empty()) << r.errors[0];
    for (const char* stem : {"normal_r", "normal_g", "normal_b"}) {
        Image n;
        ASSERT_EQ(loadNormalMap(tmp / ("out/" + std::string(stem) + ".exr"), n), "") << stem;
        ASSERT_EQ(n.width, 32);
        double sum = 0;
        int count = 0;
        Vec3 mean(0);
        for (int y = 4; y < 28; ++y) // away from the poles, where texels pinch
            for (int x = 0; x < 32; ++x) {
                const Vec3 v = glm::normalize(n.rgb(x, y));
                sum += angleDeg(v, Vec3(0, 0, 1));
                mean += v;
                ++count;
            }
        const double bias = angleDeg(mean, Vec3(0, 0, 1));
        std::printf("%s: mean angle to the ball's normal %.2f deg, of the mean normal %.2f deg\n",
                    stem, sum / count, bias);
        EXPECT_LT(sum / count, 8.0) << stem; // mostly the noise of 256 samples per texel
        EXPECT_LT(bias, 1.5) << stem;        // the tangent frames are the ball's
    }
}
