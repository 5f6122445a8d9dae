// The Hydra plugin's USD-free translation layer (plugin/translate.h) on arbitrary input: a
// material network, a mesh with primvars and subdivision tags, a light and a camera, as the
// pxr-facing code would hand them over, then the engine on what came out (the mesh builder, a
// light sample, camera rays).
//
// Input layout (every field reads as zero past the end): the network (node count, then per node
// its shader id, parameters and connections, then the surface terminal), the mesh (points,
// counts, indices, holes, tags, creases, corners, primvars), the light (type, transform,
// parameters), the camera (world-to-view, projection, lens), then the mesh's GeomSubsets (each
// with a material path and face indices, some outside the faces) and invisible faces, then
// light-linking collection ids and a prim's categories, then whether the mesh is an implicit
// surface and its parameters, then (for an implicit surface) an image size and its placements
// for a tessellation from the camera.
#include "fuzz_common.h"

#include "plugin/translate.h"
#include "render/camera.h"
#include "render/lights.h"
#include "render/trimesh.h"

#include <cstdio>
#include <cstdlib>
#include <iterator>

using namespace dermis;
using namespace dermis::hydra;
using fuzz::ByteReader;

namespace {

template <class T, size_t N> const T& pick(ByteReader& in, const T (&options)[N]) {
    return options[in.u8() % N];
}

const char* const kStrings[] = {"",
                                "sRGB",
                                "raw",
                                "auto",
                                "repeat",
                                "clamp",
                                "mirror",
                                "black",
                                "useMetadata",
                                "st",
                                "st1",
                                "a.png",
                                "/nonexistent/b.exr",
                                "linear",
                                "rgb"};

ParamValue readParam(ByteReader& in) {
    switch (in.u8() % 10) {
    case 0:
        return std::monostate();
    case 1:
        return bool(in.u8() & 1);
    case 2:
        return int(in.u32());
    case 3:
        return in.coord();
    case 4: {
        const float x = in.coord();
        return Vec2(x, in.coord());
    }
    case 5:
        return in.vec3();
    case 6: {
        const Vec3 v = in.vec3();
        return Vec4(v, in.coord());
    }
    case 7:
        return std::string(pick(in, kStrings));
    case 8: {
        AssetPath a;
        a.authored = pick(in, kStrings);
        a.resolved = pick(in, kStrings);
        return a;
    }
    default:
        return UnsupportedValue{"token[]"};
    }
}

std::string nodePath(int i) {
    return "/Materials/M/n" + std::to_string(i);
}

NetworkDesc readNetwork(ByteReader& in) {
    static const char* const ids[] = {"UsdPreviewSurface",       "UsdUVTexture",
                                      "UsdPrimvarReader_float2", "UsdPrimvarReader_float3",
                                      "UsdPrimvarReader_float",  "UsdTransform2d",
                                      "UsdPrimvarReader_int",    "NotAShader"};
    static const char* const params[] = {"diffuseColor",
                                         "emissiveColor",
                                         "specularColor",
                                         "useSpecularWorkflow",
                                         "metallic",
                                         "roughness",
                                         "clearcoat",
                                         "clearcoatRoughness",
                                         "opacity",
                                         "opacityThreshold",
                                         "ior",
                                         "normal",
                                         "displacement",
                                         "occlusion",
                                         "file",
                                         "wrapS",
                                         "wrapT",
                                         "fallback",
                                         "scale",
                                         "bias",
                                         "sourceColorSpace",
                                         "st",
                                         "varname",
                                         "in",
                                         "rotation",
                                         "translation",
                                         skin::kSkin,
                                         skin::kDiffuseNormal[0],
                                         skin::kDiffuseNormal[1],
                                         skin::kDiffuseNormal[2],
                                         skin::kSpecularNormal,
                                         skin::kSpecularIntensity,
                                         skin::kRoughness,
                                         skin::kIor,
                                         skin::kUnitsPerMm};
    static const char* const outputs[] = {"rgb",    "r",       "g",    "b", "a",
                                          "result", "surface", "rgba", "x"};
    NetworkDesc net;
    net.name = "/Materials/M";
    const int nodes = 1 + in.u8() % 6;
    for (int i = 0; i < nodes; ++i) {
        ShaderNode node;
        node.id = pick(in, ids);
        const int np = in.u8() % 8;
        for (int k = 0; k < np; ++k) {
            const std::string name = pick(in, params);
            node.params[name] = readParam(in);
        }
        const int nc = in.u8() % 4;
        for (int k = 0; k < nc; ++k) {
            const std::string input = pick(in, params);
            Connection c;
            c.node = nodePath(in.u8() % (nodes + 1)); // the last one does not exist
            c.output = pick(in, outputs);
            node.connections[input] = c;
        }
        net.nodes[nodePath(i)] = node;
    }
    const int surface = in.u8() % (nodes + 1);
    net.surface = surface == nodes ? std::string() : nodePath(surface);
    return net;
}

MeshInput readMesh(ByteReader& in) {
    static const char* const schemes[] = {"none", "catmullClark", "loop", "bilinear", "bogus"};
    static const char* const vertexRules[] = {"", "none", "edgeOnly", "edgeAndCorner", "bogus"};
    static const char* const fvarRules[] = {
        "", "none", "cornersOnly", "cornersPlus1", "cornersPlus2", "boundaries", "all", "bogus"};
    static const char* const primvars[] = {"normals",        "st",  "displayColor",
                                           "displayOpacity", "st1", "points"};
    MeshInput m;
    m.name = "/World/mesh";
    const int nv = in.u8() % 32;
    for (int i = 0; i < nv; ++i)
        m.points.push_back(in.vec3());
    const int nf = in.u8() % 24;
    size_t corners = 0;
    for (int f = 0; f < nf; ++f) {
        const uint8_t k = in.u8();
        const int c = k < 160 ? 3 : k < 208 ? 4 : k < 250 ? k % 9 : k == 250 ? -1 : int(in.u32());
        m.faceVertexCounts.push_back(c);
        corners += size_t(std::clamp(c, 0, 16));
    }
    if (in.u8() >= 224 && corners) --corners; // one index short
    for (size_t i = 0; i < corners; ++i)
        m.faceVertexIndices.push_back(in.index(nv));
    const int holes = in.u8() % 3;
    for (int i = 0; i < holes; ++i)
        m.holeIndices.push_back(in.index(nf));
    const uint8_t tags = in.u8();
    m.leftHanded = tags & 1;
    m.scheme = schemes[(tags >> 1) % 5];
    m.refineLevel = int(int8_t(in.u8()));
    m.vertexInterpolationRule = pick(in, vertexRules);
    m.faceVaryingInterpolationRule = pick(in, fvarRules);
    const int creases = in.u8() % 3;
    size_t creaseVerts = 0;
    for (int i = 0; i < creases; ++i) {
        const uint8_t k = in.u8();
        const int len = k < 240 ? k % 5 : k == 240 ? -1 : int(in.u32());
        m.creaseLengths.push_back(len);
        creaseVerts += size_t(std::clamp(len, 0, 8));
    }
    for (size_t i = 0; i < creaseVerts; ++i)
        m.creaseIndices.push_back(in.index(nv));
    const int sharpness = in.u8() % 6; // per crease, per edge or neither
    for (int i = 0; i < sharpness; ++i)
        m.creaseSharpnesses.push_back(in.coord());
    const int cornerCount = in.u8() % 3;
    for (int i = 0; i < cornerCount; ++i) {
        m.cornerIndices.push_back(in.index(nv));
        if (in.u8() & 1) m.cornerSharpnesses.push_back(in.coord());
    }
    const int npv = in.u8() % 4;
    for (int i = 0; i < npv; ++i) {
        PrimvarInput pv;
        const std::string name = pick(in, primvars);
        pv.interpolation = Interpolation(in.u8() % 6);
        pv.components = in.u8() % 5;
        pv.typeName = "float" + std::to_string(pv.components);
        size_t elements;
        switch (in.u8() % 5) {
        case 0:
            elements = size_t(nv);
            break;
        case 1:
            elements = corners;
            break;
        case 2:
            elements = size_t(nf);
            break;
        case 3:
            elements = 1;
            break;
        default:
            elements = in.u8() % 8;
            break;
        }
        const size_t values = std::min<size_t>(elements * size_t(std::max(pv.components, 1)), 512);
        for (size_t k = 0; k < values; ++k)
            pv.values.push_back(in.coord());
        m.primvars[name] = pv;
    }
    return m;
}

void readSubsets(ByteReader& in, MeshInput* m) {
    static const char* const materials[] = {"", "/Looks/Skin", "/Looks/Lips", "/Looks/Eyes"};
    const int faces = int(m->faceVertexCounts.size());
    for (int s = in.u8() % 4; s > 0; --s) {
        FaceSubsetInput subset;
        subset.name = m->name + "/subset" + std::to_string(s);
        subset.material = pick(in, materials);
        for (int k = in.u8() % 8; k > 0; --k) // sometimes outside the faces
            subset.faces.push_back(in.u8() < 240 ? in.index(faces) : int(in.u32()));
        m->subsets.push_back(subset);
    }
    for (int k = in.u8() % 3; k > 0; --k)
        m->invisibleFaces.push_back(in.index(faces));
}

// Sometimes makes the mesh an implicit surface (its points and topology are then not read), with
// parameters absent or arbitrary and a coarse tessellation (a fine one is slow to fuzz).
void readImplicitSurface(ByteReader& in, MeshInput* m) {
    using Kind = ImplicitSurfaceInput::Kind;
    static const char* const axes[] = {"", "X", "Y", "Z", "z", "W"};
    const uint8_t kind = in.u8();
    if (kind < 200) return;
    ImplicitSurfaceInput& s = m->implicitSurface;
    s.kind = Kind(1 + kind % 4);
    for (std::optional<double>* v : {&s.radius, &s.radiusTop, &s.radiusBottom, &s.height})
        if (in.u8() & 1) *v = in.coord();
    s.axis = pick(in, axes);
    const float chordErrors[] = {1e-2f, 0.05f, 0.5f, 2.0f, -1.0f};
    s.chordError = pick(in, chordErrors);
    if (std::getenv("DERMIS_FUZZ_VERBOSE"))
        std::fprintf(stderr, "translate: implicit surface %d, chord error %g\n", int(s.kind),
                     s.chordError);
}

// An implicit surface's tessellation for a view (the input's camera, an image size and up to
// three placements, read last so that older inputs keep their meaning): a power of two of
// segments from 16, or the finest, and a coarse one (cheap to fuzz) translates.
void checkImplicitView(ByteReader& in, const MeshInput& m, const CameraDesc& camera) {
    if (m.implicitSurface.kind == ImplicitSurfaceInput::Kind::None) return;
    ImplicitView view;
    view.camera = camera;
    view.width = int(in.u8()) * 8;
    view.height = int(in.u8()) * 8;
    std::vector<Mat4> transforms;
    for (int k = 1 + in.u8() % 3; k > 0; --k) {
        Mat4 xf(in.coord());
        xf[3] = Vec4(in.coord(), in.coord(), in.coord(), 1);
        transforms.push_back(xf);
    }
    const int finest = implicitSegments(m.implicitSurface, transforms, ImplicitView{});
    const int n = implicitSegments(m.implicitSurface, transforms, view);
    if (n != finest && (n < 16 || n > finest || (n & (n - 1)) != 0))
        fuzz::fail("implicit surface: " + std::to_string(n) + " segments for a view");
    if (n > 32) return;
    MeshInput coarse = m;
    coarse.implicitSurface.segments = n;
    const MeshResult r = translateMesh(coarse);
    if (r.renderable) fuzz::checkTriMesh(buildTriMesh(r.mesh), r.mesh.name);
}

// A render product's framing (read last, so that older inputs keep their meaning): its pixels
// lie inside the image or are none, and its pixel aspect is a usable number.
void checkProductFraming(ByteReader& in) {
    const float x0 = in.coord(), y0 = in.coord(), x1 = in.coord(), y1 = in.coord();
    const int width = int(in.u8()) * 64 - 128, height = int(in.u8()) * 64 - 128;
    const PixelWindow w = productPixels(x0, y0, x1, y1, width, height);
    if (!w.empty() && (w.x0 < 0 || w.y0 < 0 || w.x1 > width || w.y1 > height))
        fuzz::fail("render product: window outside its " + std::to_string(width) + "x" +
                   std::to_string(height) + " image");
    const float aspect = productPixelAspect(in.coord());
    if (!(aspect >= 1e-3f && aspect <= 1e3f)) fuzz::fail("render product: pixel aspect");
}

// A face's subset material indexes the subsets' materials; what faceMaterials resolves is a
// scene index or -1.
void checkSubsets(const MeshResult& mesh, const MeshInput& in) {
    if (!mesh.faceSubsetMaterial.empty() &&
        mesh.faceSubsetMaterial.size() != in.faceVertexCounts.size())
        fuzz::fail("subsets: " + std::to_string(mesh.faceSubsetMaterial.size()) +
                   " face materials for " + std::to_string(in.faceVertexCounts.size()) + " faces");
    for (int s : mesh.faceSubsetMaterial)
        if (s < -1 || s >= int(mesh.subsetMaterials.size()))
            fuzz::fail("subsets: face material " + std::to_string(s) + " outside the subsets'");
    const std::vector<int> scene =
        faceMaterials(mesh, [](const std::string& path) { return path == "/Looks/Lips" ? 2 : -1; });
    for (int m : scene)
        if (m != -1 && m != 2) fuzz::fail("faceMaterials: index " + std::to_string(m));
}

// Light-linking ids (some empty, some repeated, more than there are groups) and a prim's
// categories: every group in range, every prim's groups among them.
void checkLightLinks(ByteReader& in) {
    std::set<std::string> ids;
    for (int k = in.u8() % 48; k > 0; --k)
        ids.insert(in.u8() < 16 ? std::string()
                                : "/Light" + std::to_string(in.u8()) + ".collection");
    std::vector<std::string> warnings;
    const LightLinkGroups groups(ids, &warnings);
    std::vector<std::string> categories;
    for (int k = in.u8() % 6; k > 0; --k)
        categories.push_back("/Light" + std::to_string(in.u8()) + ".collection");
    for (const std::string& id : ids)
        if (const int g = groups.group(id);
            g < -1 || g >= kMaxLightGroups || (id.empty() && g != -1))
            fuzz::fail("light linking: group " + std::to_string(g) + " for '" + id + "'");
    if (groups.groupsOf(categories) >> kMaxLightGroups)
        fuzz::fail("light linking: a prim's groups exceed the ray mask");
}

Matrix4d readMatrix(ByteReader& in) {
    Matrix4d m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    switch (in.u8() % 4) {
    case 0:
        break;
    case 1: // a translation (Gf row-vector layout: the last row)
        for (int i = 12; i < 15; ++i)
            m[i] = in.coord();
        break;
    case 2: // a perspective projection from its two scale terms and the clip planes
        m[0] = in.coord();
        m[5] = in.coord();
        m[10] = in.coord();
        m[11] = -1;
        m[14] = in.coord();
        m[15] = 0;
        break;
    default:
        for (double& v : m)
            v = in.coord();
        break;
    }
    return m;
}

LightInput readLight(ByteReader& in) {
    static const char* const names[] = {
        "intensity", "exposure",     "color", "colorTemperature", "enableColorTemperature",
        "normalize", "radius",       "width", "height",           "angle",
        "length",    "texture:file", "bogus"};
    LightInput l;
    l.name = "/World/light";
    l.type = LightType(in.u8() % 6);
    l.transform = readMatrix(in);
    const int np = in.u8() % 6;
    for (int i = 0; i < np; ++i) {
        const std::string name = pick(in, names);
        l.params[name] = readParam(in);
    }
    return l;
}

} // namespace

int dermisFuzzOneTranslate(const uint8_t* data, size_t size) {
    fuzz::init();
    ByteReader in(data, size);

    const MaterialResult mat = translateMaterialNetwork(readNetwork(in));
    for (int t : {mat.material.diffuseColor.texture, mat.material.emissiveColor.texture,
                  mat.material.roughness.texture, mat.material.metallic.texture,
                  mat.material.opacity.texture, mat.material.normal.texture,
                  mat.material.specularColor.texture, mat.material.ior.texture,
                  mat.material.clearcoat.texture, mat.material.clearcoatRoughness.texture,
                  mat.material.specularIntensity.texture, mat.material.diffuseNormal[0].texture,
                  mat.material.diffuseNormal[1].texture, mat.material.diffuseNormal[2].texture,
                  mat.material.specularNormal.texture})
        if (t < -1 || t >= int(mat.textures.size()))
            fuzz::fail("material: texture index " + std::to_string(t) + " outside its " +
                       std::to_string(mat.textures.size()) + " textures");
    for (int pv : {mat.material.diffuseColor.primvar, mat.material.emissiveColor.primvar,
                   mat.material.roughness.primvar, mat.material.metallic.primvar,
                   mat.material.opacity.primvar, mat.material.specularColor.primvar,
                   mat.material.ior.primvar, mat.material.clearcoat.primvar,
                   mat.material.clearcoatRoughness.primvar, mat.material.specularIntensity.primvar})
        if (pv < -1 || pv >= int(mat.primvars.size()))
            fuzz::fail("material: primvar index " + std::to_string(pv) + " outside its " +
                       std::to_string(mat.primvars.size()) + " primvars");
    SceneDesc scene;
    PrimvarSlots slots;
    const int mi = appendMaterial(scene, mat.material, mat.textures, mat.primvars, slots);
    if (mi < 0 || size_t(mi) >= scene.materials.size()) fuzz::fail("appendMaterial: bad index");

    MeshInput meshInput = readMesh(in);

    const LightResult light = translateLight(readLight(in));
    LightSet lights;
    lights.build({light.light});
    const Vec3 p = in.vec3();
    LightSample ls;
    if (isFinite(p) && lights.sample(p, in.unit(), Vec2(in.unit(), in.unit()), &ls)) {
        if (!isFinite(ls.wi) || !isFinite(ls.radiance) || !(ls.pdf > 0) || !std::isfinite(ls.pdf) ||
            std::isnan(ls.distance))
            fuzz::fail("light sample: non-finite direction, radiance or pdf");
    }

    const Matrix4d worldToView = readMatrix(in), projection = readMatrix(in);
    const float fStop = in.coord(), focus = in.coord(), focal = in.coord();
    const CameraDesc cd = cameraFromHydra(worldToView, projection, fStop, focus, focal);
    const Camera camera(cd, 4, 4);
    for (int k = 0; k < 4; ++k)
        (void)camera.generateRay(k + 0.5f, k + 0.5f, Vec2(0.5f));
    (void)hydraDepth(projection, in.coord());

    // GeomSubsets come last in the input, so that older inputs keep their meaning.
    readSubsets(in, &meshInput);
    checkLightLinks(in);
    readImplicitSurface(in, &meshInput);
    const MeshResult mesh = translateMesh(meshInput);
    checkSubsets(mesh, meshInput);
    checkImplicitView(in, meshInput, cd);
    checkProductFraming(in);
    if (mesh.renderable) {
        MeshDesc d = mesh.mesh;
        if (const UvSet* uv = chooseUvSet(mesh, "st")) {
            d.uvs = uv->uvs;
            d.uvsFaceVarying = uv->faceVarying;
        }
        // The primvars the material and the mesh's fallback read, through refinement.
        std::set<std::string> names(mat.primvars.begin(), mat.primvars.end());
        for (const std::string& n : fallbackMaterial(mesh).primvars)
            names.insert(n);
        std::vector<std::string> missing;
        d.primvars = meshPrimvars(mesh, names, slots, &missing);
        d.refineLevel = std::min(d.refineLevel, 2); // keep an input cheap
        // DERMIS_FUZZ_VERBOSE=1: the translated mesh (for writing seeds and reading findings).
        if (std::getenv("DERMIS_FUZZ_VERBOSE")) {
            std::fprintf(
                stderr,
                "translate: mesh scheme %d level %d boundary %d, %zu creases, %zu corners\n",
                int(d.scheme), d.refineLevel, int(d.boundary), d.creaseSharpness.size(),
                d.cornerSharpness.size());
            for (const Vec3& p : d.positions)
                std::fprintf(stderr, "  v %g %g %g\n", p.x, p.y, p.z);
            size_t k = 0;
            for (int c : d.faceVertexCounts) {
                std::fprintf(stderr, "  f(%d)", c);
                for (int j = 0; j < std::clamp(c, 0, 16) && k < d.faceVertexIndices.size(); ++j)
                    std::fprintf(stderr, " %d", d.faceVertexIndices[k++]);
                std::fprintf(stderr, "\n");
            }
            for (size_t i = 0; i + 1 < d.creaseIndices.size(); i += 2)
                std::fprintf(stderr, "  crease %d %d %g\n", d.creaseIndices[i],
                             d.creaseIndices[i + 1],
                             i / 2 < d.creaseSharpness.size() ? d.creaseSharpness[i / 2] : -1.0f);
            std::fprintf(stderr, "  uvs %zu (face-varying %d), normals %zu, fvar %d, weld %d\n",
                         d.uvs.size(), int(d.uvsFaceVarying), d.normals.size(),
                         int(d.fvarInterpolation), int(d.weldUvSeams));
            for (int h : d.holeFaces)
                std::fprintf(stderr, "  hole %d\n", h);
        }
        fuzz::checkTriMesh(buildTriMesh(d), d.name);
    }

    fuzz::endInput();
    return 0;
}
