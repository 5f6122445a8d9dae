// The engine's scene description: plain data that front ends (the glTF loader,
// the Hydra plugin, the procedural demo) fill in. Nothing here knows of USD.
#pragma once

#include "core/math.h"
#include "core/primvar.h"
#include "shading/material.h"
#include "shading/texture.h"

#include <cstdint>
#include <string>
#include <vector>

namespace dermis {

enum class SubdivScheme { None, CatmullClark, Loop, Bilinear };
enum class FVarInterpolation { None, CornersOnly, CornersPlus1, CornersPlus2, Boundaries, All };
enum class BoundaryInterpolation { None, EdgeOnly, EdgeAndCorner };

// A primvar of a polygon mesh: one value (constant), one per vertex or one per corner
// (faceVarying says which when the counts agree). Fewer than four components are padded with
// zeros.
struct MeshPrimvar {
    int slot = kVertexColorSlot;
    std::vector<Vec4> values;
    bool faceVarying = false;
};

// A polygon mesh in object space. Positions are per vertex; normals, uvs and
// tangents may be per vertex (size == positions) or face-varying (size ==
// faceVertexIndices). Empty arrays mean "absent".
struct MeshDesc {
    std::string name;
    std::vector<Vec3> positions;
    std::vector<int> faceVertexCounts;
    std::vector<int> faceVertexIndices;
    std::vector<Vec3> normals;
    std::vector<Vec2> uvs;
    std::vector<Vec4> tangents; // xyz + handedness sign in w (glTF convention)
    // Values that materials read by slot (MaterialDesc inputs' `primvar`; kVertexColorSlot is
    // the vertex colours): refined and triangulated with the mesh.
    std::vector<MeshPrimvar> primvars;
    std::vector<int> holeFaces;
    // When an array's size matches both the vertices and the corners, these say
    // which it is (Hydra knows the interpolation; glTF is always per vertex).
    bool normalsFaceVarying = false, uvsFaceVarying = false, tangentsFaceVarying = false;

    SubdivScheme scheme = SubdivScheme::None;
    int refineLevel = 0;
    BoundaryInterpolation boundary = BoundaryInterpolation::EdgeAndCorner;
    FVarInterpolation fvarInterpolation = FVarInterpolation::CornersPlus1;
    std::vector<int> creaseIndices;     // vertex index pairs (an edge per pair)
    std::vector<float> creaseSharpness; // one per pair
    std::vector<int> cornerIndices;
    std::vector<float> cornerSharpness;

    int material = -1; // index into SceneDesc::materials; -1 = fallback
    // Per authored face, its own material (GeomSubsets: skin, lips and eyes on one mesh): an
    // index into SceneDesc::materials, or -1 for `material` (or the instance's override).
    // Empty: every face has `material`. The mesh is refined whole, so subsets never crack.
    std::vector<int> faceMaterials;
    bool weldUvSeams = true; // weld vertices that share a position before subdividing
    // Whether buildTriMesh derives tangents from the uvs where none are authored (a material of
    // the mesh has a tangent-space normal map); without, the TriMesh has none. Like `material`,
    // not part of `cacheVersion`: a cache adds them to a built mesh when they become needed.
    bool needsTangents = true;

    // For a GeometryCache (geometry_cache.h), which keeps built meshes between World builds:
    // `cacheSlot` names this mesh across builds (0: not cached) and `cacheVersion` changes
    // whenever any field above except `material` and `faceMaterials` does.
    uint64_t cacheSlot = 0, cacheVersion = 0;
};

// One placement of a mesh. A mesh placed more than once becomes an Embree
// instance; a mesh placed once is built in world space.
struct InstanceDesc {
    int mesh = 0;
    Mat4 transform{1};
    int material = -1;       // overrides the mesh's material when >= 0
    uint32_t primId = 0;     // for the primId AOV (Hydra prim index, glTF node index)
    uint32_t instanceId = 0; // for the instanceId AOV
    bool visibleToCamera = true;
    // False: the camera does not see the back of its faces (UsdGeom's doubleSided, false by
    // default, as Storm culls them; glTF's is the material's). Other rays see both sides.
    bool doubleSided = true;
    // The light-linking groups this placement is in (bit k: group k < kMaxLightGroups): the
    // lights linked to a group light it, and cast shadows from it, only within the group.
    uint32_t lightGroups = 0;
};

// Light-linking groups (UsdLux light and shadow link collections): each is a bit of a ray mask.
inline constexpr int kMaxLightGroups = 31;

enum class LightType { Dome, Distant, Sphere, Rect, Disk, Cylinder };

struct LightDesc {
    std::string name;
    LightType type = LightType::Distant;
    Mat4 transform{1}; // light space: -z is the emission direction for distant, rect and disk
    RGB color{1};
    float intensity = 1;
    float exposure = 0;
    bool enableColorTemperature = false;
    float colorTemperature = 6500;
    bool normalize = false; // divide by the area (sphere, rect, disk) or the solid angle (distant)
    float angleDegrees = 0.53f;  // distant: angular diameter
    float radius = 0.5f;         // sphere, disk, cylinder
    float width = 1, height = 1; // rect
    float length = 1;            // cylinder
    TextureRef texture;          // dome: lat-long image; empty path = constant colour
    bool visibleToCamera = true;
    // Light linking: the group of placements this light lights (InstanceDesc::lightGroups), and
    // the group of those that cast its shadows; -1: every placement.
    int lightLinkGroup = -1, shadowLinkGroup = -1;

    // Emitted radiance scale: intensity * 2^exposure * color * temperature.
    RGB radianceScale() const;
};

struct CameraDesc {
    Mat4 cameraToWorld{1}; // camera looks down -z, +y up
    float verticalFovDegrees = 40;
    // Screen window in the camera's normalised plane; [-1,1] x [-1,1] scaled by
    // aspect unless set (framing / data window crops and offsets go here).
    bool useScreenWindow = false;
    Vec2 screenMin{-1, -1}, screenMax{1, 1};
    float nearClip = 1e-4f, farClip = 1e30f;
    float fStop = 0;           // 0 = pinhole
    float focusDistance = 1;   // scene units
    float focalLength = 0.05f; // scene units (for the aperture radius)
    bool orthographic = false;
};

struct SceneDesc {
    std::vector<MeshDesc> meshes;
    std::vector<InstanceDesc> instances;
    std::vector<MaterialDesc> materials;
    std::vector<TextureRef> textures;
    std::vector<LightDesc> lights;
    std::vector<CameraDesc> cameras;
    std::vector<std::string> cameraNames;
};

} // namespace dermis
