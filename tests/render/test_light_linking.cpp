// Light and shadow linking (InstanceDesc::lightGroups, LightDesc::lightLinkGroup and
// shadowLinkGroup): a rim light that lights the face only, and a key light whose shadows the
// hair cap does not cast, on a head-like scene of a sphere (the face), a box above it (the cap)
// and a floor.
#include "common/render_helpers.h"

using namespace dermis;
using namespace dermis::test;

namespace {

constexpr uint32_t kFace = 1, kFloor = 2, kCap = 3; // primIds
constexpr int kRimTargets = 0, kKeyCasters = 1;     // light-linking groups

SceneDesc faceCapAndFloor() {
    SceneDesc s;
    const int grey = addMaterial(s, lambert(RGB(0.5f)));
    addMesh(s, makeSphere(1, 48, 24), Mat4(1), grey, kFace);
    s.instances.back().lightGroups = (1u << kRimTargets) | (1u << kKeyCasters);
    addMesh(s, makePlane(12),
            glm::rotate(glm::translate(Mat4(1), Vec3(0, -1, 0)), -kPi / 2, Vec3(1, 0, 0)), grey,
            kFloor);
    s.instances.back().lightGroups = 1u << kKeyCasters;
    addMesh(s, makeBox(0.6f), glm::translate(Mat4(1), Vec3(0, 2.2f, 0)), grey, kCap);
    return s;
}

// Mean radiance over the pixels of one prim (by the primId AOV).
struct PrimMeans {
    std::map<uint32_t, RGB> mean;
};
PrimMeans renderMeans(const SceneDesc& s) {
    RenderSettings rs;
    rs.width = 64;
    rs.height = 48;
    rs.samplesPerPixel = 16;
    rs.maxDepth = 4;
    const Rendered r = render(s, lookAtCamera(Vec3(0, 1.2f, 6), Vec3(0, 0.2f, 0), 40), rs);
    const Image color = r.color(), prim = r.renderer->film().resolve(Aov::PrimId);
    std::map<uint32_t, std::pair<RGB, int>> sum;
    for (int y = 0; y < color.height; ++y)
        for (int x = 0; x < color.width; ++x) {
            const float id = prim.at(x, y)[0];
            if (id < 0) continue;
            auto& [c, n] = sum[uint32_t(std::lround(id))];
            c += color.rgb(x, y);
            ++n;
        }
    PrimMeans m;
    for (const auto& [id, cn] : sum)
        m.mean[id] = cn.first / float(std::max(cn.second, 1));
    return m;
}

} // namespace

TEST(LightLinking, ARimLightLinkedToTheFaceLightsNothingElse) {
    SceneDesc s = faceCapAndFloor();
    s.lights.push_back(distantLight(Vec3(1, 0.3f, 0.2f), 3));
    const PrimMeans all = renderMeans(s);
    s.lights.back().lightLinkGroup = kRimTargets;
    const PrimMeans linked = renderMeans(s);
    EXPECT_GT(all.mean.at(kFloor).x, 0.05f);
    // The floor keeps only the light the face bounces onto it.
    EXPECT_LT(linked.mean.at(kFloor).x, 0.1f * all.mean.at(kFloor).x);
    EXPECT_LT(linked.mean.at(kCap).x, 0.1f * all.mean.at(kCap).x);
    // The face keeps its own light, less what the lit floor bounced onto it.
    EXPECT_LE(linked.mean.at(kFace).x, all.mean.at(kFace).x);
    EXPECT_GT(linked.mean.at(kFace).x, 0.75f * all.mean.at(kFace).x);
}

TEST(LightLinking, AKeyLightCastsNoShadowFromAPrimOutsideItsShadowLink) {
    SceneDesc s = faceCapAndFloor();
    s.lights.push_back(distantLight(Vec3(0, 1, 0.15f), 3)); // from above: the cap shades the face
    const PrimMeans shadowed = renderMeans(s);
    s.lights.back().shadowLinkGroup = kKeyCasters; // the face and floor cast, the cap does not
    const PrimMeans unshadowed = renderMeans(s);
    SceneDesc noCap = s;
    noCap.meshes.pop_back();
    noCap.instances.pop_back();
    const float bare = renderMeans(noCap).mean.at(kFace).x;
    // Unshadowed, the face is lit as with no cap at all (but for the light the cap bounces).
    EXPECT_LT(shadowed.mean.at(kFace).x, 0.95f * bare) << "the cap shades too little to test";
    EXPECT_NEAR(unshadowed.mean.at(kFace).x, bare, 0.03f * bare) << "the cap still shades the face";
    // The face's own shadow on the floor stays; the cap's is gone: the floor is a little
    // brighter, never darker.
    EXPECT_GE(unshadowed.mean.at(kFloor).x, shadowed.mean.at(kFloor).x);
    // A light-linking group outside the ray mask's range links everything (warned).
    s.lights.back().shadowLinkGroup = kMaxLightGroups;
    EXPECT_NEAR(renderMeans(s).mean.at(kFace).x, shadowed.mean.at(kFace).x,
                0.02f * shadowed.mean.at(kFace).x);
}
