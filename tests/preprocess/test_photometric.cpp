// Photometric stereo on analytic captures with known normals.
#include "preprocess/photometric.h"
#include "preprocess_test_util.h"

using namespace dermis;
using namespace dermis::test;

namespace {

PhotometricResult compute(const ImageSet& set, const PhotometricParams& params = {}) {
    PhotometricResult res;
    std::vector<std::string> errors;
    EXPECT_TRUE(computePhotometricNormals(set, params, res, errors));
    for (const std::string& e : errors)
        ADD_FAILURE() << e;
    return res;
}

void expectFinite(const PhotometricResult& r) {
    for (const Image& n : r.diffuseNormal)
        EXPECT_FALSE(hasNonFinite(n));
    EXPECT_FALSE(hasNonFinite(r.specularNormal));
    EXPECT_FALSE(hasNonFinite(r.diffuseAlbedo));
    EXPECT_FALSE(hasNonFinite(r.specularAlbedo));
    EXPECT_FALSE(hasNonFinite(r.measured));
}

} // namespace

// The closed form the fixtures rely on, checked by quadrature over the sphere:
// E_c = int max(0, n.w) dw = pi, E_i = int (w_i + 1)/2 max(0, n.w) dw = pi/2 + (pi/3) n_i.
TEST(Photometric, GradientIrradianceMatchesClosedForm) {
    const Vec3 normals[] = {glm::normalize(Vec3(0, 0, 1)), glm::normalize(Vec3(1, 2, 3)),
                            glm::normalize(Vec3(-0.7f, 0.2f, 0.1f)), Vec3(0, -1, 0)};
    const int nTheta = 600, nPhi = 1200;
    for (const Vec3& n : normals) {
        double ec = 0, e[3] = {0, 0, 0};
        for (int i = 0; i < nTheta; ++i) {
            const double theta = (i + 0.5) * M_PI / nTheta;
            const double dA = std::sin(theta) * (M_PI / nTheta) * (2 * M_PI / nPhi);
            for (int j = 0; j < nPhi; ++j) {
                const double phi = (j + 0.5) * 2 * M_PI / nPhi;
                const double w[3] = {std::sin(theta) * std::cos(phi),
                                     std::sin(theta) * std::sin(phi), std::cos(theta)};
                const double cosine = std::max(0.0, n.x * w[0] + n.y * w[1] + n.z * w[2]);
                ec += cosine * dA;
                for (int k = 0; k < 3; ++k)
                    e[k] += 0.5 * (w[k] + 1.0) * cosine * dA;
            }
        }
        EXPECT_NEAR(ec, M_PI, 1e-4);
        for (int k = 0; k < 3; ++k)
            EXPECT_NEAR(e[k], M_PI / 2 + M_PI / 3 * n[k], 1e-4);
        // And so the radiance fixture: rho / pi * E.
        const RGB rho(0.5f);
        EXPECT_NEAR(lambertianRadiance(n, rho, kPatternC).x, 0.5 / M_PI * ec, 1e-4);
        for (int k = 0; k < 3; ++k)
            EXPECT_NEAR(lambertianRadiance(n, rho, k + 1).x, 0.5 / M_PI * e[k], 1e-4);
    }
}

TEST(Photometric, LambertianSphereNormalsPerChannel) {
    const int w = 96, h = 96;
    SceneFns fns;
    fns.normal = [&](int x, int y, Vec3& n) { return sphereNormal(x, y, w, h, n); };
    fns.albedo = [](int, int) { return RGB(0.7f, 0.45f, 0.3f); };
    const ImageSet set = renderCapture(w, h, fns);
    const PhotometricResult r = compute(set);
    expectFinite(r);
    for (int k = 0; k < 3; ++k) {
        const AngleStats s = compareFields(r.diffuseNormal[k], fns.normal);
        EXPECT_GT(s.count, size_t(w * h / 2));
        EXPECT_LT(s.mean, 1.0) << "channel " << k;
        EXPECT_LT(s.max, 0.1) << "channel " << k;
    }
    // Outside the disc everything is dark: masked and given (0,0,1).
    size_t outside = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            Vec3 n;
            if (sphereNormal(x, y, w, h, n)) {
                EXPECT_NEAR(r.diffuseAlbedo.rgb(x, y).y, 0.45f, 1e-6f);
                continue;
            }
            ++outside;
            EXPECT_EQ(r.measured.at(x, y)[0], 0.0f);
            EXPECT_EQ(r.diffuseNormal[1].rgb(x, y), Vec3(0, 0, 1));
        }
    for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(r.maskedFraction[k], double(outside) / (w * h), 1e-9);
    EXPECT_EQ(r.maskedFraction[3], 1.0); // no parallel set, no specular normal
    EXPECT_NEAR(r.angleRG, 0.0, 0.05);
}

TEST(Photometric, BumpyPlaneWithVaryingAlbedo) {
    const int w = 80, h = 64;
    SceneFns fns;
    fns.normal = [](int x, int y, Vec3& n) {
        n = bumpyPlaneNormal(float(x), float(y), 2.5f, 16.0f);
        return true;
    };
    fns.albedo = [](int x, int y) {
        return RGB(0.2f + 0.6f * x / 80.0f, 0.3f + 0.3f * y / 64.0f, 0.15f);
    };
    const PhotometricResult r = compute(renderCapture(w, h, fns));
    expectFinite(r);
    for (int k = 0; k < 3; ++k) {
        const AngleStats s = compareFields(r.diffuseNormal[k], fns.normal);
        EXPECT_EQ(s.count, size_t(w * h));
        EXPECT_LT(s.mean, 1.0);
        EXPECT_EQ(r.maskedFraction[k], 0.0);
    }
}

// The specular normal from parallel - cross, with known mirror reflection vectors.
TEST(Photometric, SpecularNormalFromReflectionVector) {
    const int w = 64, h = 48;
    auto specNormal = [](int x, int y) {
        return glm::normalize(Vec3(0.6f * std::sin(0.2f * x), 0.5f * std::cos(0.15f * y), 1.0f));
    };
    const RGB rhoS(0.08f, 0.09f, 0.1f);
    for (int mode = 0; mode < 3; ++mode) {
        // 0: default view (0,0,1); 1: another constant view; 2: a per-pixel view image.
        auto viewAt = [&](int x, int y) {
            if (mode == 0) return Vec3(0, 0, 1);
            if (mode == 1) return glm::normalize(Vec3(0.3f, -0.2f, 1.0f));
            return glm::normalize(Vec3((x - w / 2.0f) / w, (h / 2.0f - y) / h, 1.5f));
        };
        SceneFns fns;
        fns.normal = [](int x, int y, Vec3& n) {
            n = bumpyPlaneNormal(float(x), float(y), 1.0f, 20.0f);
            return true;
        };
        fns.albedo = [](int, int) { return RGB(0.6f, 0.4f, 0.3f); };
        fns.specular = [&](int x, int y, Vec3& r, RGB& rho) {
            const Vec3 n = specNormal(x, y), v = viewAt(x, y);
            r = 2.0f * glm::dot(n, v) * n - v;
            rho = rhoS;
            return true;
        };
        ImageSet set = renderCapture(w, h, fns);
        PhotometricParams params;
        if (mode == 1) params.view = Vec3(0.3f, -0.2f, 1.0f); // normalised by the solver
        if (mode == 2) {
            set.view = Image(w, h, 3);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    set.view.setRgb(x, y, viewAt(x, y));
        }
        const PhotometricResult r = compute(set, params);
        expectFinite(r);
        const AngleStats s = compareFields(r.specularNormal, [&](int x, int y, Vec3& n) {
            n = specNormal(x, y);
            return true;
        });
        EXPECT_LT(s.max, 0.05) << "mode " << mode;
        EXPECT_EQ(r.maskedFraction[3], 0.0);
        EXPECT_NEAR(r.specularAlbedo.rgb(5, 7).z, rhoS.z, 1e-6f);
        // The diffuse normals are not disturbed by the specular layer.
        EXPECT_LT(compareFields(r.diffuseNormal[0], fns.normal).mean, 1.0);
    }
}

// Clipped and NaN pixels are masked and given the specular normal; dark pixels too.
TEST(Photometric, MasksClippedDarkAndNaNPixels) {
    const int w = 40, h = 30;
    SceneFns fns;
    fns.normal = [](int x, int y, Vec3& n) {
        n = bumpyPlaneNormal(float(x), float(y), 1.5f, 12.0f);
        return true;
    };
    fns.albedo = [](int, int) { return RGB(0.6f, 0.4f, 0.3f); };
    fns.specular = [](int, int, Vec3& r, RGB& rho) {
        r = glm::normalize(Vec3(0.1f, 0.2f, 1.0f));
        rho = RGB(0.1f);
        return true;
    };
    ImageSet set = renderCapture(w, h, fns);
    set.cross[kPatternX].at(3, 4)[1] = 2.0f; // green clipped
    set.cross[kPatternC].at(10, 10)[0] = std::nanf("");
    set.cross[kPatternZ].at(20, 5)[2] = std::numeric_limits<float>::infinity();
    // Dark diffuse, but the specular layer is still there.
    for (int p = 0; p < kPatternCount; ++p) {
        set.cross[p].setRgb(30, 20, RGB(1e-5f));
        set.parallel[p].setRgb(
            30, 20,
            RGB(1e-5f) + mirrorRadiance(glm::normalize(Vec3(0.1f, 0.2f, 1.0f)), RGB(0.1f), p));
    }
    PhotometricParams params;
    params.clipLevel = 1.5f;
    const PhotometricResult r = compute(set, params);
    expectFinite(r);
    const Vec3 expectedSpec =
        glm::normalize(glm::normalize(Vec3(0.1f, 0.2f, 1.0f)) + Vec3(0, 0, 1));
    // Clipped green only: red and blue still measured, green takes the specular normal.
    EXPECT_EQ(r.measured.at(3, 4)[0], 1.0f);
    EXPECT_EQ(r.measured.at(3, 4)[1], 0.0f);
    EXPECT_EQ(r.measured.at(3, 4)[3], 0.0f); // any clipped input masks the specular normal
    // The specular normal at (3,4) was masked, so green falls back to the mean of R and B.
    EXPECT_LT(angleDeg(r.diffuseNormal[1].rgb(3, 4),
                       glm::normalize(r.diffuseNormal[0].rgb(3, 4) + r.diffuseNormal[2].rgb(3, 4))),
              1e-3);
    // NaN, Inf: every output masked there.
    for (int c = 0; c < 4; ++c)
        EXPECT_EQ(r.measured.at(10, 10)[c], 0.0f);
    EXPECT_EQ(r.diffuseNormal[0].rgb(10, 10), Vec3(0, 0, 1));
    EXPECT_EQ(r.diffuseAlbedo.rgb(10, 10).x, 0.0f);
    for (int c = 0; c < 4; ++c)
        EXPECT_EQ(r.measured.at(20, 5)[c], 0.0f);
    // Dark pixel: diffuse masked, the (valid) specular normal is the fallback.
    for (int k = 0; k < 3; ++k) {
        EXPECT_EQ(r.measured.at(30, 20)[k], 0.0f);
        EXPECT_LT(angleDeg(r.diffuseNormal[k].rgb(30, 20), expectedSpec), 1e-3);
    }
    const double n = double(w * h);
    EXPECT_NEAR(r.maskedFraction[0], 3.0 / n, 1e-9);
    EXPECT_NEAR(r.maskedFraction[1], 4.0 / n, 1e-9);
    EXPECT_NEAR(r.maskedFraction[2], 3.0 / n, 1e-9);
    EXPECT_NEAR(r.maskedFraction[3], 3.0 / n, 1e-9);
}

// Degenerate data: zero gradients, a constant image, negative values.
TEST(Photometric, DegenerateDataNeverGivesNaN) {
    const int w = 16, h = 16;
    ImageSet set;
    for (int p = 0; p < kPatternCount; ++p) {
        set.cross[p] = Image(w, h, 3, 0.5f);    // 2X - C = 0.5: points along (1,1,1)
        set.parallel[p] = Image(w, h, 3, 0.5f); // no specular at all
    }
    set.cross[kPatternC].setRgb(2, 2, RGB(1.0f)); // 2X - C = 0 there
    set.cross[kPatternX].setRgb(4, 4, RGB(-3.0f));
    const PhotometricResult r = compute(set);
    expectFinite(r);
    EXPECT_EQ(r.maskedFraction[3], 1.0);
    EXPECT_EQ(r.measured.at(2, 2)[0], 0.0f);
    for (const Image& img : r.diffuseNormal)
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                EXPECT_NEAR(glm::length(img.rgb(x, y)), 1.0f, 1e-5f);
}

TEST(Photometric, RejectsBadParameters) {
    ImageSet set;
    for (int p = 0; p < kPatternCount; ++p)
        set.cross[p] = Image(4, 4, 3, 0.5f);
    PhotometricParams params;
    params.view = Vec3(0);
    params.darkThreshold = -1.0f;
    PhotometricResult r;
    std::vector<std::string> errors;
    EXPECT_FALSE(computePhotometricNormals(set, params, r, errors));
    EXPECT_EQ(errors.size(), 2u);
}

TEST(Photometric, RobustMaximumIgnoresOutliersAndNaN) {
    Image img(100, 1, 3);
    for (int x = 0; x < 100; ++x)
        img.setRgb(x, 0, RGB(float(x + 1)));
    img.setRgb(99, 0, RGB(1e9f));
    img.setRgb(98, 0, RGB(std::nanf("")));
    EXPECT_LE(robustMaximum(img, 0, 0.95f), 100.0f);
    EXPECT_GE(robustMaximum(img, 0, 0.95f), 90.0f);
    EXPECT_EQ(robustMaximum(Image(4, 4, 3), 1, 0.99f), 0.0f);
}

TEST(NormalMap, TangentSpaceRoundTrip) {
    const int w = 8, h = 8;
    Image normals(w, h, 3), frameN(w, h, 3), frameT(w, h, 4);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const Vec3 n = glm::normalize(Vec3(0.3f * x - 1.0f, 0.2f * y - 0.5f, 1.0f));
            const Frame f(n);
            frameN.setRgb(x, y, n);
            frameT.setRgb(x, y, f.t + 0.1f * n); // not orthogonal: Gram-Schmidt fixes it
            frameT.at(x, y)[3] = 1.0f;
            normals.setRgb(x, y, f.toWorld(glm::normalize(Vec3(0.2f, -0.1f, 1.0f))));
        }
    frameN.setRgb(0, 0, Vec3(std::nanf(""))); // no frame there
    const Image local = toTangentSpace(normals, frameN, frameT);
    EXPECT_FALSE(hasNonFinite(local));
    EXPECT_EQ(local.rgb(0, 0), Vec3(0, 0, 1));
    for (int y = 0; y < h; ++y)
        for (int x = (y == 0); x < w; ++x)
            EXPECT_LT(angleDeg(local.rgb(x, y), glm::normalize(Vec3(0.2f, -0.1f, 1.0f))), 1e-3);
}
