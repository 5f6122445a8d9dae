// The loader, bad input, manifests, the content-hash skip and file outputs.
#include "common/log_capture.h"
#include "core/log.h"
#include "preprocess/hashcache.h"
#include "preprocess/jobs.h"
#include "preprocess/manifest.h"
#include "preprocess_test_util.h"
#include "shading/color.h"

#include <fstream>
#include <iterator>

using namespace dermis;
using namespace dermis::test;

namespace {

constexpr int kSize = 32;

ImageSet sphereCapture(bool withParallel = true) {
    SceneFns fns;
    fns.normal = [](int x, int y, Vec3& n) { return sphereNormal(x, y, kSize, kSize, n); };
    fns.albedo = [](int, int) { return RGB(0.6f, 0.4f, 0.3f); };
    if (withParallel)
        fns.specular = [](int x, int y, Vec3& r, RGB& rho) {
            Vec3 n;
            if (!sphereNormal(x, y, kSize, kSize, n)) return false;
            r = 2.0f * n.z * n - Vec3(0, 0, 1);
            rho = RGB(0.05f);
            return true;
        };
    return renderCapture(kSize, kSize, fns);
}

std::string readBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

JobOutcome runPhotometricOn(const std::string& in, const std::string& out, bool png16 = false) {
    PhotometricJob job;
    job.inputDir = in;
    job.outputDir = out;
    job.png16 = png16;
    return runPhotometricJob(job);
}

// A capture broken by `breakIt` must fail with a one-line error containing
// `mention` and leave the output folder unwritten.
void expectRejected(const std::function<void(const std::string& dir)>& breakIt,
                    const std::string& mention) {
    TempDir tmp;
    const std::string in = tmp / "capture", out = tmp / "out";
    fs::create_directories(in);
    writeCapture(sphereCapture(), in);
    breakIt(in);
    const JobOutcome o = runPhotometricOn(in, out);
    EXPECT_FALSE(o.ok);
    ASSERT_FALSE(o.errors.empty());
    bool mentioned = false;
    for (const std::string& e : o.errors) {
        EXPECT_EQ(e.find('\n'), std::string::npos) << e;
        mentioned = mentioned || e.find(mention) != std::string::npos;
    }
    EXPECT_TRUE(mentioned) << "no error mentions '" << mention << "'; first: " << o.errors[0];
    EXPECT_TRUE(o.written.empty());
    EXPECT_EQ(countFiles(out), 0);
    EXPECT_FALSE(fs::exists(out));
}

} // namespace

TEST(ImageSetLoader, FindsAndLoadsByNamingConvention) {
    TempDir tmp;
    writeCapture(sphereCapture(), tmp.path());
    std::vector<std::string> errors;
    const ImageSetPaths paths = findImageSet(tmp.path(), errors);
    EXPECT_TRUE(errors.empty());
    EXPECT_TRUE(missingImages(paths, tmp.path()).empty());
    EXPECT_EQ(paths.all().size(), 8u);
    ImageSet set;
    ASSERT_TRUE(loadImageSet(paths, "", set, errors)) << (errors.empty() ? "" : errors[0]);
    EXPECT_TRUE(set.hasParallel());
    EXPECT_FALSE(set.integerSource);
    EXPECT_EQ(set.width(), kSize);
    // Float files are taken as they are.
    EXPECT_EQ(set.cross[kPatternC].rgb(16, 16), RGB(0.6f, 0.4f, 0.3f));
}

TEST(ImageSetLoader, IntegerImagesAreLinearisedFromSrgbUnlessToldOtherwise) {
    TempDir tmp;
    for (int p = 0; p < kPatternCount; ++p)
        ASSERT_EQ(writeImageAtomic(tmp / (std::string("cross_") + kPatternNames[p] + ".png"),
                                   Image(4, 4, 3, 0.5f), 8),
                  "");
    std::vector<std::string> errors;
    const ImageSetPaths paths = findImageSet(tmp.path(), errors);
    ImageSet set;
    ASSERT_TRUE(loadImageSet(paths, "", set, errors)) << (errors.empty() ? "" : errors[0]);
    EXPECT_TRUE(set.integerSource);
    const float code = 128.0f / 255.0f; // 0.5 as stored in 8 bits
    EXPECT_NEAR(set.cross[kPatternX].rgb(1, 1).x, srgbToLinear(code), 1e-3f);
    ASSERT_TRUE(loadImageSet(paths, "linear", set, errors));
    EXPECT_NEAR(set.cross[kPatternX].rgb(1, 1).x, code, 1e-6f);
}

// A capture stored as 16-bit sRGB PNG still gives sub-degree normals.
TEST(ImageSetLoader, SixteenBitSrgbCaptureGivesAccurateNormals) {
    TempDir tmp;
    const ImageSet set = sphereCapture(false);
    for (int p = 0; p < kPatternCount; ++p) {
        Image enc = set.cross[p];
        for (float& v : enc.pixels)
            v = linearToSrgb(v);
        ASSERT_EQ(
            writeImageAtomic(tmp / (std::string("cross_") + kPatternNames[p] + ".png"), enc, 16),
            "");
    }
    std::vector<std::string> errors;
    ImageSet loaded;
    ASSERT_TRUE(loadImageSet(findImageSet(tmp.path(), errors), "", loaded, errors));
    PhotometricResult r;
    PhotometricParams params;
    params.clipLevel = 0.999f;
    ASSERT_TRUE(computePhotometricNormals(loaded, params, r, errors));
    for (int k = 0; k < 3; ++k) {
        const AngleStats s = compareFields(r.diffuseNormal[k], [](int x, int y, Vec3& n) {
            return sphereNormal(x, y, kSize, kSize, n) && n.z > 0.1f;
        });
        EXPECT_LT(s.mean, 1.0);
    }
}

TEST(BadInput, MissingImage) {
    expectRejected([](const std::string& d) { fs::remove(d + "/cross_y.exr"); }, "cross_y");
}

TEST(BadInput, IncompleteParallelSet) {
    expectRejected([](const std::string& d) { fs::remove(d + "/parallel_z.exr"); }, "parallel_z");
}

TEST(BadInput, MismatchedSizes) {
    expectRejected(
        [](const std::string& d) {
            ASSERT_EQ(writeImageAtomic(d + "/cross_x.exr", Image(16, 32, 3, 0.3f)), "");
        },
        "cross_x.exr': size 16x32");
}

TEST(BadInput, OneChannelImage) {
    expectRejected(
        [](const std::string& d) {
            ASSERT_EQ(writeImageAtomic(d + "/cross_z.exr", Image(kSize, kSize, 1, 0.3f)), "");
        },
        "cross_z.exr': 1 channel(s), need at least 3");
}

TEST(BadInput, AllDarkImage) {
    expectRejected(
        [](const std::string& d) {
            ASSERT_EQ(writeImageAtomic(d + "/cross_x.exr", Image(kSize, kSize, 3, 0.0f)), "");
        },
        "cross_x.exr': all dark");
}

TEST(BadInput, CorruptFile) {
    expectRejected(
        [](const std::string& d) { std::ofstream(d + "/cross_c.exr") << "not an image"; },
        "cross_c.exr");
}

TEST(BadInput, TwoFilesForOneImage) {
    expectRejected(
        [](const std::string& d) { fs::copy_file(d + "/cross_c.exr", d + "/cross_c.tif"); },
        "several files for 'cross_c'");
}

TEST(BadInput, NaNTexelsGiveNoNaNOutputs) {
    TempDir tmp;
    ImageSet set = sphereCapture();
    set.cross[kPatternX].setRgb(16, 16, RGB(std::nanf("")));
    set.parallel[kPatternC].setRgb(10, 12, RGB(std::numeric_limits<float>::infinity()));
    set.cross[kPatternC].setRgb(20, 8, RGB(std::nanf("")));
    writeCapture(set, tmp / "in");
    const JobOutcome o = runPhotometricOn(tmp / "in", tmp / "out");
    ASSERT_TRUE(o.ok) << (o.errors.empty() ? "" : o.errors[0]);
    for (const std::string& path : o.written) {
        if (fs::path(path).extension() != ".exr") continue;
        Image img;
        ASSERT_TRUE(readImage(path, img).ok);
        EXPECT_FALSE(hasNonFinite(img)) << path;
    }
}

TEST(Hash, DetectsChanges) {
    ContentHash a, b, c;
    a.addString("ab");
    a.addString("c");
    b.addString("a");
    b.addString("bc");
    EXPECT_NE(a.value(), b.value());
    c.addString("ab");
    c.addString("c");
    EXPECT_EQ(a.hex(), c.hex());
    EXPECT_EQ(a.hex().size(), std::string("fnv1a64:").size() + 16);
    TempDir tmp;
    std::ofstream(tmp / "f") << "hello";
    ContentHash f1, f2;
    EXPECT_EQ(f1.addFile(tmp / "f"), "");
    std::ofstream(tmp / "f") << "hellp";
    EXPECT_EQ(f2.addFile(tmp / "f"), "");
    EXPECT_NE(f1.value(), f2.value());
    EXPECT_NE(ContentHash().addFile(tmp / "nope"), "");
    EXPECT_EQ(canonicalNumber(0.1f), "0.100000001");
    EXPECT_EQ(canonicalNumber(kInfinity), "inf");
}

TEST(Manifest, RoundTripAndUpToDate) {
    TempDir tmp;
    Manifest m;
    m.command = "fuse";
    m.hash = "fnv1a64:0123456789abcdef";
    m.parameters = {{"sigma", "4"}};
    m.inputs = {{"measured", "/x/m.exr", ""}};
    m.outputs = {{"fused", "fused.exr", "float"}};
    m.statistics = {{"mean", 1.5}, {"bad", std::nan("")}};
    m.timingsSeconds = {{"total", 0.25}};
    const std::string path = tmp / "fused.manifest.json";
    ASSERT_EQ(writeManifest(path, m), "");
    Manifest back;
    ASSERT_EQ(readManifest(path, back), "");
    EXPECT_EQ(back.command, "fuse");
    EXPECT_EQ(back.hash, m.hash);
    EXPECT_EQ(back.parameters, m.parameters);
    ASSERT_EQ(back.outputs.size(), 1u);
    EXPECT_EQ(back.outputs[0].encoding, "float");
    EXPECT_EQ(back.statistics[0].second, 1.5);
    EXPECT_TRUE(std::isnan(back.statistics[1].second)); // written as null
    EXPECT_FALSE(manifestUpToDate(path, m.hash));       // fused.exr does not exist
    std::ofstream(tmp / "fused.exr") << "x";
    EXPECT_TRUE(manifestUpToDate(path, m.hash));
    EXPECT_FALSE(manifestUpToDate(path, "fnv1a64:0000000000000000"));
    std::ofstream(tmp / "broken.json") << "{ not json";
    EXPECT_NE(readManifest(tmp / "broken.json", back), "");
    EXPECT_FALSE(manifestUpToDate(tmp / "broken.json", m.hash));
}

TEST(Jobs, PhotometricWritesOutputsAndManifestThenSkipsARerun) {
    TempDir tmp;
    const std::string in = tmp / "in", out = tmp / "out";
    writeCapture(sphereCapture(), in);
    JobOutcome o = runPhotometricOn(in, out);
    ASSERT_TRUE(o.ok) << (o.errors.empty() ? "" : o.errors[0]);
    EXPECT_FALSE(o.skipped);
    for (const char* name :
         {"normal_r.exr", "normal_g.exr", "normal_b.exr", "normal_specular.exr",
          "albedo_diffuse.exr", "albedo_specular.exr", "measured.exr", "manifest.json"})
        EXPECT_TRUE(fs::exists(out + "/" + name)) << name;
    Manifest m;
    ASSERT_EQ(readManifest(out + "/manifest.json", m), "");
    EXPECT_EQ(m.command, "photometric");
    EXPECT_EQ(m.inputs.size(), 8u);
    EXPECT_EQ(m.outputs.size(), 7u);
    bool hasMasked = false;
    for (const auto& [k, v] : m.statistics)
        if (k == "masked_fraction_specular") {
            hasMasked = true;
            EXPECT_GT(v, 0.1); // the corners outside the sphere
        }
    EXPECT_TRUE(hasMasked);
    Image normal;
    ASSERT_TRUE(readImage(out + "/normal_g.exr", normal).ok);
    EXPECT_LT(compareFields(normal,
                            [](int x, int y, Vec3& n) {
                                return sphereNormal(x, y, kSize, kSize, n) && n.z > 0.1f;
                            })
                  .mean,
              1.0);

    const auto stamp = fs::last_write_time(out + "/normal_r.exr");
    {
        LogCapture log;
        o = runPhotometricOn(in, out);
        EXPECT_TRUE(o.ok);
        EXPECT_TRUE(o.skipped);
        EXPECT_TRUE(log.contains("up to date"));
    }
    EXPECT_EQ(fs::last_write_time(out + "/normal_r.exr"), stamp);

    // A changed parameter, a missing output or a changed input each recompute.
    PhotometricJob job;
    job.inputDir = in;
    job.outputDir = out;
    job.params.darkThreshold = 0.05f;
    EXPECT_FALSE(runPhotometricJob(job).skipped);
    EXPECT_FALSE(runPhotometricOn(in, out).skipped); // back to the defaults
    EXPECT_TRUE(runPhotometricOn(in, out).skipped);
    fs::remove(out + "/albedo_specular.exr");
    EXPECT_FALSE(runPhotometricOn(in, out).skipped);
    ImageSet changed = sphereCapture();
    changed.cross[kPatternC].setRgb(3, 3, RGB(0.01f));
    writeCapture(changed, in);
    EXPECT_FALSE(runPhotometricOn(in, out).skipped);
}

TEST(Jobs, Png16OutputsAreEncoded) {
    TempDir tmp;
    writeCapture(sphereCapture(), tmp / "in");
    ASSERT_TRUE(runPhotometricOn(tmp / "in", tmp / "exr").ok);
    ASSERT_TRUE(runPhotometricOn(tmp / "in", tmp / "png", true).ok);
    Image exr, png, albedo;
    ASSERT_TRUE(readImage(tmp / "exr/normal_b.exr", exr).ok);
    const ImageReadResult r = readImage(tmp / "png/normal_b.png", png);
    ASSERT_TRUE(r.ok);
    EXPECT_EQ(r.bitsPerChannel, 16);
    for (size_t i = 0; i < exr.pixels.size(); ++i)
        EXPECT_NEAR(2.0f * png.pixels[i] - 1.0f, exr.pixels[i], 1e-4f);
    ASSERT_TRUE(readImage(tmp / "png/albedo_diffuse.png", albedo).ok);
    EXPECT_NEAR(albedo.rgb(16, 16).x, linearToSrgb(0.6f), 1e-4f);
    // The mask's 4th channel is 0 outside the sphere: PNG's alpha must not touch RGB.
    Image maskExr, maskPng;
    ASSERT_TRUE(readImage(tmp / "exr/measured.exr", maskExr).ok);
    ASSERT_TRUE(readImage(tmp / "png/measured.png", maskPng).ok);
    EXPECT_EQ(maskExr.channels, 4);
    EXPECT_EQ(maskPng.pixels, maskExr.pixels);
}

TEST(Jobs, SynthesizeThenFuseEndToEnd) {
    TempDir tmp;
    Image n(48, 40, 3);
    for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 48; ++x)
            n.setRgb(x, y, bumpyPlaneNormal(float(x), float(y), 1.0f, 10.0f));
    // Stored as an 8-bit map, 0.5 n + 0.5, as most detail maps are.
    Image enc = n;
    for (float& v : enc.pixels)
        v = 0.5f * v + 0.5f;
    ASSERT_EQ(writeImageAtomic(tmp / "detail.png", enc, 8), "");
    SynthesizeJob s;
    s.normalMap = tmp / "detail.png";
    s.texelMm = 0.05f;
    s.outputDir = tmp / "synth";
    JobOutcome o = runSynthesizeJob(s);
    ASSERT_TRUE(o.ok) << (o.errors.empty() ? "" : o.errors[0]);
    EXPECT_EQ(o.written.size(), 4u);
    EXPECT_TRUE(runSynthesizeJob(s).skipped);
    Image red;
    ASSERT_TRUE(readImage(tmp / "synth/normal_r.exr", red).ok);
    // Slopes reach 32 degrees; red, the blurriest, flattens them but keeps the mean.
    EXPECT_LT(meanAngleDeg(sanitizeNormals(red), n), 30.0);
    EXPECT_GT(meanAngleDeg(sanitizeNormals(red), n), 1.0);

    Image flat(48, 40, 3);
    for (int y = 0; y < 40; ++y)
        for (int x = 0; x < 48; ++x)
            flat.setRgb(x, y, Vec3(0, 0, 1));
    ASSERT_EQ(writeImageAtomic(tmp / "flat.exr", flat), "");
    FuseJob f;
    f.measured = tmp / "synth/normal_r.exr";
    f.meshNormals = tmp / "flat.exr";
    f.sigma = 4.0f;
    f.output = tmp / "fused.png";
    o = runFuseJob(f);
    ASSERT_TRUE(o.ok) << (o.errors.empty() ? "" : o.errors[0]);
    EXPECT_TRUE(fs::exists(tmp / "fused.png"));
    EXPECT_TRUE(fs::exists(fuseManifestPath(tmp / "fused.png")));
    EXPECT_TRUE(runFuseJob(f).skipped);
    f.output = tmp / "fused.jpg";
    EXPECT_FALSE(runFuseJob(f).ok);
}

TEST(Jobs, RefusesToWriteOverAnInput) {
    TempDir tmp;
    Image n(16, 16, 3);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x)
            n.setRgb(x, y, Vec3(0, 0, 1));
    ASSERT_EQ(writeImageAtomic(tmp / "m.exr", n), "");
    ASSERT_EQ(writeImageAtomic(tmp / "t.exr", n), "");
    const std::string before = readBytes(tmp / "m.exr");
    FuseJob f;
    f.measured = tmp / "m.exr";
    f.meshNormals = tmp / "t.exr";
    f.sigma = 2.0f;
    f.output = tmp / "./m.exr";
    JobOutcome o = runFuseJob(f);
    EXPECT_FALSE(o.ok);
    ASSERT_FALSE(o.errors.empty());
    EXPECT_NE(o.errors[0].find("refusing to write over an input"), std::string::npos)
        << o.errors[0];
    EXPECT_EQ(readBytes(tmp / "m.exr"), before);

    // The synthetic route's normal_r.exr output is its own input here.
    ASSERT_EQ(writeImageAtomic(tmp / "normal_r.exr", n), "");
    SynthesizeJob s;
    s.normalMap = tmp / "normal_r.exr";
    s.texelMm = 0.1f;
    s.outputDir = tmp.path();
    o = runSynthesizeJob(s);
    EXPECT_FALSE(o.ok);
    EXPECT_FALSE(fs::exists(tmp / "normal_g.exr"));
}

TEST(Maps, ChartMapsFromFloatAndIntegerFiles) {
    TempDir tmp;
    Image ids(4, 1, 1);
    ids.pixels = {-1.0f, 0.0f, 3.0f, 2.9f};
    ASSERT_EQ(writeImageAtomic(tmp / "charts.exr", ids), "");
    ChartMap c;
    ASSERT_EQ(loadChartMap(tmp / "charts.exr", c), "");
    EXPECT_EQ(c.ids, (std::vector<int>{-1, 0, 3, 3}));
    ids.pixels = {0.0f, 1.0f / 65535.0f, 7.0f / 65535.0f, 1.0f};
    ASSERT_EQ(writeImageAtomic(tmp / "charts.png", ids, 16), "");
    ASSERT_EQ(loadChartMap(tmp / "charts.png", c), "");
    EXPECT_EQ(c.ids, (std::vector<int>{-1, 1, 7, 65535}));
    Image one(4, 4, 1, 0.5f);
    ASSERT_EQ(writeImageAtomic(tmp / "one.exr", one), "");
    Image n;
    const std::string err = loadNormalMap(tmp / "one.exr", n);
    EXPECT_NE(err.find("1 channel(s)"), std::string::npos) << err;
}
