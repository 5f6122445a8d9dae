// Scenes with closed-form answers.
#include "common/render_helpers.h"

using namespace dermis;
using namespace dermis::test;

namespace {

// Faceted sphere: per-corner face normals, so shading and geometry agree exactly.
MeshDesc facetedSphere(float r) {
    MeshDesc m = makeSphere(r, 48, 24);
    m.normals.clear();
    for (size_t f = 0; f < m.faceVertexCounts.size(); ++f) {
        const int* i = &m.faceVertexIndices[3 * f];
        const Vec3 n = glm::normalize(glm::cross(m.positions[i[1]] - m.positions[i[0]],
                                                 m.positions[i[2]] - m.positions[i[0]]));
        for (int k = 0; k < 3; ++k)
            m.normals.push_back(n);
    }
    m.uvs.clear();
    m.normalsFaceVarying = true;
    return m;
}

LightDesc dome(float radiance) {
    LightDesc l;
    l.type = LightType::Dome;
    l.intensity = radiance;
    return l;
}

// Mean colour over the pixels whose first hit, and their neighbours' (so that
// jittered samples cannot miss), is prim `id`.
RGB meanOverPrim(const Renderer& r, int id, int* count = nullptr) {
    const Image c = r.film().resolve(Aov::Color), p = r.film().resolve(Aov::PrimId);
    auto is = [&](int x, int y) {
        return x >= 0 && y >= 0 && x < p.width && y < p.height && int(p.at(x, y)[0]) == id;
    };
    RGB sum(0);
    int n = 0;
    for (int y = 0; y < c.height; ++y)
        for (int x = 0; x < c.width; ++x)
            if (is(x, y) && is(x - 1, y) && is(x + 1, y) && is(x, y - 1) && is(x, y + 1)) {
                sum += c.rgb(x, y);
                ++n;
            }
    if (count) *count = n;
    return n ? sum / float(n) : RGB(0);
}

} // namespace

TEST(Analytic, WhiteFurnaceSphereReturnsItsAlbedo) {
    for (float a : {0.5f, 0.8f}) {
        SceneDesc s;
        addMesh(s, facetedSphere(1), Mat4(1), addMaterial(s, lambert(RGB(a))), 7);
        s.lights.push_back(dome(1));
        RenderSettings rs;
        rs.width = rs.height = 48;
        rs.samplesPerPixel = 512;
        const Rendered r = render(s, lookAtCamera(Vec3(0, 0, 6), Vec3(0)), rs);
        int n = 0;
        const RGB m = meanOverPrim(*r.renderer, 7, &n);
        ASSERT_GT(n, 500);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(m[c], a, a * 0.005f) << "albedo " << a;
    }
}

TEST(Analytic, PlaneUnderADistantLightMatchesTheClosedForm) {
    const float a = 0.6f, e = 3.0f;
    for (float theta : {0.0f, 0.7f, 1.3f}) {
        SceneDesc s;
        addMesh(s, makePlane(4), Mat4(1), addMaterial(s, lambert(RGB(a))), 1);
        s.lights.push_back(distantLight(Vec3(std::sin(theta), 0, std::cos(theta)), e));
        RenderSettings rs;
        rs.width = rs.height = 16;
        rs.samplesPerPixel = 4;
        const Rendered r = render(s, lookAtCamera(Vec3(0.3f, 0.2f, 5), Vec3(0)), rs);
        const float expected = a * e * std::cos(theta) / kPi;
        const Image c = r.color();
        for (int y = 4; y < 12; ++y)
            for (int x = 4; x < 12; ++x)
                EXPECT_NEAR(c.rgb(x, y).y, expected, expected * 1e-4f) << theta;
    }
}

// An instance the camera may not see still casts its shadow: a white sheet over half of a
// lit plane, unseen, leaves that half dark (seen, it would be brighter than the plane).
TEST(Analytic, CameraInvisibleInstancesCastShadowsUnseen) {
    const float a = 0.5f;
    SceneDesc s;
    addMesh(s, makePlane(4), Mat4(1), addMaterial(s, lambert(RGB(a))), 1);
    addMesh(s, makePlane(4), glm::translate(Mat4(1), Vec3(-2, 0, 0.5f)),
            addMaterial(s, lambert(RGB(0.8f))), 2);
    s.instances.back().visibleToCamera = false;
    s.lights.push_back(distantLight(Vec3(0, 0, 1), 1));
    RenderSettings rs;
    rs.width = rs.height = 8;
    rs.samplesPerPixel = 4;
    rs.maxDepth = 1; // direct light only: the sheet's underside lights the plane otherwise
    const Image img = render(s, lookAtCamera(Vec3(0, 0, 3), Vec3(0), 20), rs).color();
    int dark = 0, lit = 0;
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            const float v = img.rgb(x, y).y;
            dark += v < 0.01f;
            lit += std::abs(v - a / kPi) < 0.05f * a / kPi;
        }
    EXPECT_EQ(dark, 32);
    EXPECT_EQ(lit, 32);
}

TEST(Analytic, DiskAndSphereLightsMatchTheirIrradiance) {
    // Lambertian plane; a point straight below a disk of radius R at height h receives
    // E = pi Le R^2 / (h^2 + R^2); below a sphere of radius R at distance d, E = pi Le (R/d)^2.
    const float a = 0.5f, le = 2.0f, R = 0.5f, h = 2.0f;
    for (LightType type : {LightType::Disk, LightType::Sphere, LightType::Rect}) {
        SceneDesc s;
        addMesh(s, makePlane(0.05f), Mat4(1), addMaterial(s, lambert(RGB(a))), 1);
        LightDesc l;
        l.type = type;
        l.intensity = le;
        l.radius = R;
        l.width = l.height = 2 * R;
        l.transform = glm::translate(Mat4(1), Vec3(0, 0, h)); // disk and rect emit along -z
        l.visibleToCamera = false;
        s.lights.push_back(l);
        RenderSettings rs;
        rs.width = rs.height = 8;
        rs.samplesPerPixel = 4096;
        CameraDesc cam = lookAtCamera(Vec3(0, -0.001f, 1.0f), Vec3(0), 1.0f);
        const Rendered r = render(s, cam, rs);
        float expected =
            type == LightType::Disk ? a * le * R * R / (h * h + R * R) : a * le * (R / h) * (R / h);
        if (type == LightType::Rect) {
            // Square of side 2R at height h, point below its centre (Sloan's closed form, 4
            // quarters).
            const float x = R / h;
            const float ff =
                4 * (x / std::sqrt(1 + x * x) * std::atan(x / std::sqrt(1 + x * x))) / (2 * kPi);
            expected = a * le * ff * 2; // E = pi Le F, L = a E / pi
        }
        const RGB m = meanOverPrim(*r.renderer, 1);
        EXPECT_NEAR(m.x, expected, expected * 0.01f) << int(type);
    }
}

TEST(Analytic, LightsBelowFloatResolutionStillLight) {
    // Each would have an infinite sampling pdf in float (no light at all, or a NaN):
    // - a sphere with R / d = 5e-5, where 1 - cos(theta_max) rounds to 0: E = pi Le (R/d)^2;
    // - a rect of area A at d = 1e18, whose pdf d^2 / A overflows: E = Le A / d^2;
    // - a normalised distant light 0.01 degrees wide, whose cos(half angle) rounds to 1: E = Le.
    const float a = 0.5f, side = 0.0316f;
    for (LightType type : {LightType::Sphere, LightType::Rect, LightType::Distant}) {
        const float h = type == LightType::Rect ? 1e18f : 2.0f;
        const float le = type == LightType::Sphere ? 4e8f : type == LightType::Rect ? 1e38f : 3;
        SceneDesc s;
        addMesh(s, makePlane(0.05f), Mat4(1), addMaterial(s, lambert(RGB(a))), 1);
        LightDesc l;
        l.type = type;
        l.intensity = le;
        l.radius = 1e-4f;
        l.width = l.height = side;
        l.angleDegrees = 0.01f;
        l.normalize = type == LightType::Distant;
        l.transform = glm::translate(Mat4(1), Vec3(0, 0, h)); // rect and distant: along -z
        l.visibleToCamera = false;
        s.lights.push_back(l);
        RenderSettings rs;
        rs.width = rs.height = 8;
        rs.samplesPerPixel = 16;
        const Rendered r = render(s, lookAtCamera(Vec3(0, -0.001f, 1.0f), Vec3(0), 1.0f), rs);
        const float irradiance = type == LightType::Sphere
                                     ? kPi * le * (l.radius / h) * (l.radius / h)
                                 : type == LightType::Rect ? le * side * side / h / h
                                                           : le;
        const float expected = a / kPi * irradiance;
        EXPECT_NEAR(meanOverPrim(*r.renderer, 1).x, expected, expected * 0.01f) << int(type);
    }
}

TEST(Analytic, SameImageForAnyThreadCount) {
    SceneDesc s;
    addMesh(s, makeSphere(1), Mat4(1), addMaterial(s, MaterialDesc::defaultSkin()), 1);
    addMesh(s, makePlane(6), glm::translate(Mat4(1), Vec3(0, 0, -1)),
            addMaterial(s, lambert(RGB(0.5f))), 2);
    s.lights.push_back(dome(0.5f));
    s.lights.push_back(distantLight(Vec3(1, 1, 2), 2));
    RenderSettings rs;
    rs.width = rs.height = 40;
    rs.samplesPerPixel = 8;
    rs.seed = 1234;
    rs.threads = 1;
    const Image one = render(s, lookAtCamera(Vec3(0, -4, 3), Vec3(0)), rs).color();
    rs.threads = 2;
    const Image two = render(s, lookAtCamera(Vec3(0, -4, 3), Vec3(0)), rs).color();
    rs.seed = 99;
    const Image other = render(s, lookAtCamera(Vec3(0, -4, 3), Vec3(0)), rs).color();
    EXPECT_EQ(one.pixels, two.pixels);
    EXPECT_NE(one.pixels, other.pixels);
}

TEST(Analytic, NoSelfIntersectionAcrossScales) {
    // A sphere lit by a delta light: every pixel facing the light must be lit (shadow acne
    // would make some black), at scene scales from 1e-4 to 1e4, placed far from the origin.
    for (float scale : {1e-4f, 1e-2f, 1.0f, 1e2f, 1e4f}) {
        SceneDesc s;
        const Vec3 centre = Vec3(3, -2, 5) * scale;
        addMesh(s, makeSphere(scale, 96, 48), glm::translate(Mat4(1), centre),
                addMaterial(s, lambert(RGB(0.8f))), 1);
        const Vec3 l = glm::normalize(Vec3(0.3f, 0.4f, 1));
        s.lights.push_back(distantLight(l, 1));
        RenderSettings rs;
        rs.width = rs.height = 64;
        rs.samplesPerPixel = 1;
        const Rendered r = render(s, lookAtCamera(centre + l * (4 * scale), centre), rs);
        const Image c = r.color(), n = r.renderer->film().resolve(Aov::Normal),
                    p = r.renderer->film().resolve(Aov::PrimId);
        int lit = 0, acne = 0;
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 64; ++x) {
                if (int(p.at(x, y)[0]) != 1) continue;
                if (glm::dot(n.rgb(x, y), l) < 0.2f) continue;
                ++lit;
                acne += c.rgb(x, y).x <= 0;
            }
        EXPECT_GT(lit, 500) << scale;
        EXPECT_EQ(acne, 0) << "scale " << scale;
    }
}

TEST(Analytic, NoLightLeaksIntoAClosedBox) {
    for (float scale : {1e-4f, 1.0f, 1e4f}) {
        SceneDesc s;
        addMesh(s, makeBox(scale), Mat4(1), addMaterial(s, lambert(RGB(0.9f))), 1);
        s.lights.push_back(distantLight(Vec3(0.2f, 0.5f, 1), 10));
        LightDesc bright = dome(5);
        bright.visibleToCamera = false;
        s.lights.push_back(bright);
        RenderSettings rs;
        rs.width = rs.height = 32;
        rs.samplesPerPixel = 16;
        CameraDesc cam = lookAtCamera(Vec3(0.1f, 0.2f, 0.3f) * scale, Vec3(1, 1, -1) * scale, 100);
        const Rendered r = render(s, cam, rs);
        const Image c = r.color();
        float maxV = 0;
        for (float v : c.pixels)
            maxV = std::max(maxV, v);
        EXPECT_EQ(maxV, 0.0f) << "scale " << scale;
        // Black because the box is there: every pixel sees its inside (without the box the
        // image would be black too, the dome being invisible to the camera).
        const Image ids = r.renderer->film().resolve(Aov::PrimId);
        for (float id : ids.pixels)
            ASSERT_EQ(id, 1.0f) << "scale " << scale << ": a pixel does not see the box";
    }
}

TEST(Analytic, TexturedDomeIsImportanceSampledWithoutBias) {
    // A plane under a lat-long dome with a bright patch: its radiance must equal
    // albedo / pi times the irradiance summed directly over the image's texels.
    const std::string dir = tempDir("dome");
    const int w = 64, h = 32;
    Image env(w, h, 3, 0.2f);
    for (int y = 4; y < 9; ++y)
        for (int x = 40; x < 46; ++x)
            env.setRgb(x, y, Vec3(30, 20, 10));
    ASSERT_EQ(writeImageAtomic(dir + "/env.exr", env, 32), "");
    SceneDesc s;
    // The plane faces +y (the dome's pole) so that the whole upper hemisphere is seen.
    Mat4 faceUp = glm::rotate(Mat4(1), -kPi / 2, Vec3(1, 0, 0));
    const float a = 0.5f;
    addMesh(s, makePlane(0.02f), faceUp, addMaterial(s, lambert(RGB(a))), 1);
    LightDesc dome;
    dome.type = LightType::Dome;
    dome.texture.path = dir + "/env.exr";
    dome.visibleToCamera = false;
    s.lights.push_back(dome);
    RGB irradiance(0);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const float theta = (y + 0.5f) / h * kPi;
            const float cosT = std::cos(theta);
            if (cosT <= 0) continue;
            const float dOmega = (kTwoPi / w) * (kPi / h) * std::sin(theta);
            irradiance += env.rgb(x, y) * cosT * dOmega;
        }
    const RGB expected = a / kPi * irradiance;
    RenderSettings rs;
    rs.width = rs.height = 8;
    rs.samplesPerPixel = 2048;
    const Rendered r = render(s, lookAtCamera(Vec3(0, 0.5f, 0.001f), Vec3(0), 1.0f), rs);
    const RGB m = meanOverPrim(*r.renderer, 1);
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(m[c], expected[c], expected[c] * 0.02f) << c;
}

TEST(Analytic, DepthOfFieldBlursOnlyWhatIsOutOfFocus) {
    // Two planes with a black/white edge, one at the focus distance, one twice as far.
    auto edgeScene = [](float z) {
        SceneDesc s;
        MeshDesc left = makePlane(2), right = makePlane(2);
        addMesh(s, left, glm::translate(Mat4(1), Vec3(-1, 0, z)), addMaterial(s, lambert(RGB(0))),
                1);
        addMesh(s, right, glm::translate(Mat4(1), Vec3(1, 0, z)), addMaterial(s, lambert(RGB(1))),
                2);
        LightDesc d;
        d.type = LightType::Dome;
        d.visibleToCamera = false;
        s.lights.push_back(d);
        return s;
    };
    auto edgeWidth = [](const Image& img) {
        // Pixels along the middle row strictly between 10% and 90% of white.
        int n = 0;
        for (int x = 0; x < img.width; ++x) {
            const float v = img.rgb(x, img.height / 2).x;
            n += v > 0.1f && v < 0.9f;
        }
        return n;
    };
    CameraDesc cam = lookAtCamera(Vec3(0, 0, 5), Vec3(0, 0, 0), 8);
    cam.fStop = 2;
    cam.focalLength =
        2; // aperture radius 0.5: a circle of confusion of ~5 pixels at twice the focus distance
    cam.focusDistance = 5;
    RenderSettings rs;
    rs.width = 64;
    rs.height = 8;
    rs.samplesPerPixel = 64;
    const int sharp = edgeWidth(render(edgeScene(0), cam, rs).color());
    const int blurred = edgeWidth(render(edgeScene(-5), cam, rs).color());
    cam.fStop = 0; // pinhole: both sharp
    const int pinhole = edgeWidth(render(edgeScene(-5), cam, rs).color());
    EXPECT_LE(sharp, 2);
    EXPECT_LE(pinhole, 2);
    EXPECT_GE(blurred, 4);
}

// UsdGeom's and glTF's doubleSided false: the camera does not see a face's back (it looks
// through, at what is behind), while light still meets both sides.
TEST(Analytic, SingleSidedFacesAreCulledForTheCameraOnly) {
    for (bool doubleSided : {true, false}) {
        SceneDesc s;
        addMesh(s, makePlane(4), Mat4(1), addMaterial(s, lambert(RGB(0.8f))), 1); // faces +z
        s.instances.back().doubleSided = doubleSided;
        LightDesc sky = dome(0.5f); // seen by the camera
        s.lights.push_back(sky);
        RenderSettings rs;
        rs.width = rs.height = 8;
        rs.samplesPerPixel = 16;
        // Every pixel sees the plane (1 unit of it across, of 4): their mean.
        auto mean = [](const Image& img) {
            double m = 0;
            for (int i = 0; i < img.width * img.height; ++i)
                m += img.pixels[size_t(i) * 3] / double(img.width * img.height);
            return m;
        };
        // From below: the plane's back, lit by the dome from below (0.8 x 0.5).
        const Rendered below = render(s, lookAtCamera(Vec3(0, 0.01f, -3), Vec3(0), 20), rs);
        const Image ids = below.renderer->film().resolve(Aov::PrimId);
        if (doubleSided) {
            EXPECT_NEAR(mean(below.color()), 0.4, 0.01);
            EXPECT_EQ(ids.at(4, 4)[0], 1.0f);
        } else {
            EXPECT_NEAR(mean(below.color()), 0.5, 1e-4); // the sky behind the plane
            EXPECT_EQ(ids.at(4, 4)[0], -1.0f);
        }
        // From above, the front either way.
        const Image above = render(s, lookAtCamera(Vec3(0, 0.01f, 3), Vec3(0), 20), rs).color();
        EXPECT_NEAR(mean(above), 0.4, 0.01);
    }
}
