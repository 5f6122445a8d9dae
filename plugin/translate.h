// The USD-free half of the Hydra plugin: what a material network, a mesh or a
// Hydra camera *means* for the engine. The pxr-facing code (hdDermis) only
// copies VtValues into the plain structs below; every decision (defaults of
// unauthored inputs, the skin extension inputs, primvar layouts, subdivision
// tags, winding, depth conventions) is made here, so it is unit-tested and
// fuzzed without OpenUSD (tests/translate).
#pragma once

#include "render/film.h"
#include "render/scene.h"

#include <array>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <variant>
#include <vector>

namespace dermis::hydra {

// ---------------------------------------------------------------------------
// Material networks

// An asset-valued parameter: as authored, and as resolved by the host ("" when
// the resolver could not find it).
struct AssetPath {
    std::string authored;
    std::string resolved;
};
// A parameter of a type the translation does not read; kept so that messages
// can name the type instead of silently using a default.
struct UnsupportedValue {
    std::string typeName;
};
using ParamValue = std::variant<std::monostate, bool, int, float, Vec2, Vec3, Vec4, std::string,
                                AssetPath, UnsupportedValue>;

struct Connection {
    std::string node;   // upstream node path
    std::string output; // its output name ("rgb", "r", "result"...)
};

// One shader node as Hydra delivers it: only authored parameters are present.
struct ShaderNode {
    std::string id; // Sdr identifier: UsdPreviewSurface, UsdUVTexture, ...
    std::map<std::string, ParamValue> params;
    std::map<std::string, Connection> connections; // input name -> first upstream
};

struct NetworkDesc {
    std::string name;                        // the material prim, for messages
    std::map<std::string, ShaderNode> nodes; // by node path
    std::string surface;                     // path of the surface terminal node; "" = none
};

// Names of the skin inputs on a UsdPreviewSurface (DermisSkinAPI), without
// the "inputs:" prefix, as they arrive in Hydra parameters.
namespace skin {
inline constexpr const char* kPrefix = "dermis:";
inline constexpr const char* kDiffuseNormal[3] = {"dermis:diffuseNormalR", "dermis:diffuseNormalG",
                                                  "dermis:diffuseNormalB"};
inline constexpr const char* kSpecularNormal = "dermis:specularNormal";
inline constexpr const char* kSpecularIntensity = "dermis:specularIntensity";
inline constexpr const char* kRoughness = "dermis:roughness";
inline constexpr const char* kSkin = "dermis:skin";
inline constexpr const char* kIor = "dermis:ior";
inline constexpr const char* kUnitsPerMm = "dermis:unitsPerMm";
inline constexpr const char* kShadingMode = "dermis:shadingMode";
// The defaults are the engine's (shading/material.h, skin_defaults); usd_schemas/schema.usda
// declares the same values, which a test checks.
} // namespace skin

struct MaterialResult {
    MaterialDesc material = MaterialDesc::fallback();
    std::vector<TextureRef> textures; // the material's texture indices point into this list
    std::string uvPrimvar = "st";     // primvar the textures read (UsdPrimvarReader varname)
    // The primvars that UsdPrimvarReaders on the material's inputs read (their varnames): an
    // input's `primvar` is an index into this list, which appendMaterial makes a scene slot. The
    // input's value is the reader's fallback, for meshes without the primvar.
    std::vector<std::string> primvars;
    // dermis:unitsPerMm was authored; else the scene's units apply (setUnitsPerMm...).
    bool unitsPerMmAuthored = false;
    std::vector<std::string> warnings;
    bool valid = false; // false: no usable surface; callers use their fallback
};

// Translates a UsdPreviewSurface network (UsdUVTexture, UsdPrimvarReader_*,
// UsdTransform2d upstream) into a MaterialDesc. Never throws; anything it
// cannot use is replaced by the UsdPreviewSurface default and reported.
MaterialResult translateMaterialNetwork(const NetworkDesc& network);

// Scene-wide slots of the primvars that materials read (MeshPrimvar::slot, the material inputs'
// `primvar`): one per name, numbered from 1 (kVertexColorSlot is glTF's vertex colours).
class PrimvarSlots {
  public:
    int slot(const std::string& name);

  private:
    std::map<std::string, int> slots_;
};

// Appends a material and its textures to a scene, rebasing texture indices and making the
// indices of the primvars it reads (`primvars`, MaterialResult::primvars) their scene slots.
// Returns the new material's index.
int appendMaterial(SceneDesc& scene, MaterialDesc material, const std::vector<TextureRef>& textures,
                   const std::vector<std::string>& primvars, PrimvarSlots& slots);

// ---------------------------------------------------------------------------
// Meshes

enum class Interpolation { Constant, Uniform, Varying, Vertex, FaceVarying, Instance };

// A primvar's values flattened to floats (indices already applied), with the
// number of components of its element type (0 = the type is not numeric).
struct PrimvarInput {
    Interpolation interpolation = Interpolation::Vertex;
    int components = 0;
    std::vector<float> values;
    std::string typeName; // for messages
    bool operator==(const PrimvarInput& o) const {
        return interpolation == o.interpolation && components == o.components &&
               values == o.values && typeName == o.typeName;
    }
    bool operator!=(const PrimvarInput& o) const { return !(*this == o); }
};

// A GeomSubset of a mesh's faces with the material bound to it (HdGeomSubset).
struct FaceSubsetInput {
    std::string name;     // the subset prim, for messages
    std::string material; // path of the bound material; "" = none (the mesh's applies)
    std::vector<int> faces;
};

// The largest distance of an implicit surface from its triangles, as a fraction of its radius:
// a silhouette 2,000 pixels across is round to 0.2 pixel. A sphere is about 50,000 triangles.
inline constexpr float kImplicitChordError = 2e-4f;

// A UsdGeom implicit surface (Sphere, Cylinder and Cylinder_1, Cone, Capsule and Capsule_1) as
// Hydra gives it: its parameters as the host has them (absent: the schema's fallback). Its mesh is
// the engine's own tessellation (kImplicitChordError), not the host's coarse one.
struct ImplicitSurfaceInput {
    enum class Kind { None, Sphere, Cylinder, Cone, Capsule };
    Kind kind = Kind::None;
    std::optional<double> radius, radiusTop, radiusBottom, height;
    std::string axis; // X | Y | Z ("" = Z)
    // The tessellation's largest distance from the surface, as a fraction of its radius
    // (kImplicitChordError; 1,024 segments around its axis at most), unless `segments` (> 0)
    // gives its segments around the axis (implicitSegments: from the view).
    float chordError = kImplicitChordError;
    int segments = 0;
    bool operator==(const ImplicitSurfaceInput& o) const {
        return kind == o.kind && radius == o.radius && radiusTop == o.radiusTop &&
               radiusBottom == o.radiusBottom && height == o.height && axis == o.axis &&
               chordError == o.chordError && segments == o.segments;
    }
    bool operator!=(const ImplicitSurfaceInput& o) const { return !(*this == o); }
};

// The largest distance, in pixels on screen, of an implicit surface's tessellation from the
// surface for the view it is rendered in.
inline constexpr float kImplicitPixelError = 0.25f;

// Where implicit surfaces are seen from, for their tessellation: the camera and the image's size
// in pixels (height 0: no view, the finest tessellation).
struct ImplicitView {
    CameraDesc camera;
    int width = 0, height = 0;
};

// The segments around the axis of `shape` placed by `transforms` (object to world) for `view`
// (a dicing camera's choice): the fewest that keep the tessellation within kImplicitPixelError
// pixels of the surface at the placement nearest the camera (measured at the near side of its
// bounding sphere, on or off screen: shadows and reflections show it too), rounded up to a power
// of two from 16 so that the camera's small moves keep the tessellation, and at most what
// kImplicitChordError needs (224 segments). The finest without a view, with the camera inside a
// bounding sphere, or for parameters or transforms that are not finite.
int implicitSegments(const ImplicitSurfaceInput& shape, const std::vector<Mat4>& transforms,
                     const ImplicitView& view);

// A render product's data window (NDC, y up: render settings) as pixels of its width x height
// image (y down), clamped to the image; empty when it holds no pixel or a coordinate is not a
// number (the product is then skipped).
PixelWindow productPixels(float ndcMinX, float ndcMinY, float ndcMaxX, float ndcMaxY, int width,
                          int height);
// A product's pixel aspect ratio, or 1 (UsdRender's fallback: square pixels) for one that is not
// a number or outside 1e-3..1e3.
float productPixelAspect(float pixelAspect);

struct MeshInput {
    std::string name; // prim path, for messages
    // Kind::None: a mesh, from the fields below. Otherwise the shape replaces points and
    // topology, and only constant primvars apply (the others describe the host's tessellation).
    ImplicitSurfaceInput implicitSurface;
    std::vector<Vec3> points;
    std::vector<int> faceVertexCounts, faceVertexIndices, holeIndices;
    bool leftHanded = false;
    std::string scheme = "none"; // catmullClark | loop | bilinear | none
    int refineLevel = 0;
    std::string vertexInterpolationRule;      // none | edgeOnly | edgeAndCorner ("" = default)
    std::string faceVaryingInterpolationRule; // none | cornersOnly | cornersPlus1 | ... | all
    std::vector<int> creaseIndices, creaseLengths;
    std::vector<float> creaseSharpnesses; // per crease or per crease edge
    std::vector<int> cornerIndices;
    std::vector<float> cornerSharpnesses;
    std::map<std::string, PrimvarInput> primvars; // normals, st, displayColor, ...
    std::vector<FaceSubsetInput> subsets;
    std::vector<int> invisibleFaces; // of invisible subsets: not rendered, like holes
};

// A 2-component primvar in MeshDesc's layout (per vertex or per corner).
struct UvSet {
    std::vector<Vec2> uvs;
    bool faceVarying = false;
};
// A numeric primvar of 1 to 4 components in MeshDesc's layout, for materials that read it: one
// value (constant), per vertex (vertex, varying), or per corner (faceVarying; uniform ones are
// spread to their faces' corners). A scalar fills the four components, so that a colour input
// reads it as grey; other sizes are padded with zeros.
struct PrimvarSet {
    std::vector<Vec4> values;
    bool faceVarying = false;
};

struct MeshResult {
    MeshDesc mesh;                       // uvs left empty: see uvSets
    std::map<std::string, UvSet> uvSets; // candidate uv sets by primvar name
    // Every numeric primvar but points and normals, by name, for the materials that read one
    // (MaterialResult::primvars; meshPrimvars).
    std::map<std::string, PrimvarSet> primvarSets;
    // The fallback material's colour and opacity: constant, or the mean of a varying one, which
    // the fallback material then reads per point (displayColorVaries: primvarSets has it).
    RGB displayColor{0.18f};
    float displayOpacity = 1;
    bool displayColorVaries = false, displayOpacityVaries = false;
    bool renderable = false; // false: nothing to render (no faces, no points)
    // The materials of the subsets (paths, in order of first use) and, per authored face, the
    // index into them of its subset's; -1: the face is in no subset with a material, and has
    // the mesh's. Both empty without such subsets. A face in two subsets keeps the first's.
    std::vector<std::string> subsetMaterials;
    std::vector<int> faceSubsetMaterial;
    std::vector<std::string> warnings;
};

MeshResult translateMesh(const MeshInput& in);

// The mesh's MeshDesc::faceMaterials: each subset material as `sceneMaterial` finds it in
// the scene (an index, or -1 when the scene has no such material: those faces keep the mesh's
// material, as Storm does). Empty when no face has a material of its own.
std::vector<int> faceMaterials(const MeshResult& mesh,
                               const std::function<int(const std::string&)>& sceneMaterial);

// The uv set a mesh uses with a material that reads `primvar`: that set, else
// "st", else none.
const UvSet* chooseUvSet(const MeshResult& mesh, const std::string& primvar);

// The material a mesh without a bound material renders with: a grey UsdPreviewSurface in the
// mesh's displayColor and displayOpacity (read per point where they vary).
MaterialResult fallbackMaterial(const MeshResult& mesh);

// The mesh's primvars of the given names (those its materials read), in their scene slots. A
// name the mesh has no usable primvar of is left out (its readers' fallbacks apply) and added
// to `missing`.
std::vector<MeshPrimvar> meshPrimvars(const MeshResult& mesh, const std::set<std::string>& names,
                                      PrimvarSlots& slots, std::vector<std::string>* missing);

// ---------------------------------------------------------------------------
// Camera and AOV conventions

// A 4x4 matrix in Gf memory order (row-major, row vectors: p' = p * M).
using Matrix4d = std::array<double, 16>;

Mat4 toMat4(const Matrix4d& m); // same memory: glm's column-major with column vectors

// The engine camera that reproduces a Hydra world-to-view and projection
// matrix (the projection maps the data window to NDC, as HdRenderPassState
// returns it). fStop <= 0 means a pinhole; lengths are in scene units.
CameraDesc cameraFromHydra(const Matrix4d& worldToView, const Matrix4d& projection, float fStop,
                           float focusDistance, float focalLength);

// Hydra's depth AOV value (NDC z mapped to [0, 1]) for an eye-space depth (the
// distance along the view axis; infinite for a miss, which gives 1).
float hydraDepth(const Matrix4d& projection, float eyeDepth);

// ---------------------------------------------------------------------------
// Lights

// A UsdLux light as Hydra delivers it: GetLightParamValue for each parameter
// name of HdLightTokens (intensity, exposure, color, colorTemperature,
// enableColorTemperature, normalize, radius, width, height, angle, length,
// texture:file), missing when the host gave nothing.
struct LightInput {
    std::string name;
    LightType type = LightType::Distant;
    Matrix4d transform{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    std::map<std::string, ParamValue> params;
};

struct LightResult {
    LightDesc light;
    std::vector<std::string> warnings;
};

LightResult translateLight(const LightInput& in);

// Light linking as Hydra delivers it: each light's lightLink and shadowLink collection ids (""
// for everything) and each prim's categories (the ids of the collections it is in). Each id
// some light names becomes a group (a bit of InstanceDesc::lightGroups), in sorted order, up to
// kMaxLightGroups; the ids past that link everything, with a warning.
class LightLinkGroups {
  public:
    LightLinkGroups(const std::set<std::string>& ids, std::vector<std::string>* warnings);
    int group(const std::string& id) const; // -1: "" or an id without a group
    uint32_t groupsOf(const std::vector<std::string>& categories) const;

  private:
    std::map<std::string, int> groups_;
};

} // namespace dermis::hydra
