// Material descriptions (what an asset says) and their evaluation at a surface
// point into a Bsdf (what the integrator uses). Two kinds share one model:
//  - PreviewSurface: the UsdPreviewSurface specification (diffuse, specular or
//    metallic workflow, GGX, clearcoat, emission, opacity, ior, normal map);
//  - Skin: the wavelength-dependent normal maps technique: diffuse albedo with
//    one normal map per colour channel, a Kelemen/Szirmay-Kalos Beckmann
//    specular on the specular normal map (or the mesh normal), Schlick F0 0.028.
#pragma once

#include "bsdf.h"
#include "core/primvar.h"
#include "texture.h"

#include <optional>
#include <string>
#include <vector>

namespace dermis {

// How a material is shaded: each skin material names its own (MaterialDesc::shadingMode), and
// a render may override every material's choice (ShadingOptions::mode, for comparisons).
enum class ShadingMode {
    Wavelength,    // each colour channel with its own diffuse normal map (the technique)
    NormalMap,     // one normal map for every channel (the "chalky" baseline)
    Geometry,      // mesh normals only
    SssRandomWalk, // volumetric random walk (reference)
    SssDipole,     // Jensen-Buhler hierarchical dipole
    Hybrid,        // wavelength for light leaving near its entry, a coarse dipole cache further
};
constexpr int kShadingModeCount = 6;
// The subsurface modes replace the diffuse layer by light transport in a medium below the
// specular layer (render/subsurface.h).
bool isSubsurfaceMode(ShadingMode m);
// The subsurface modes and the hybrid mode: a medium below the surface that light crosses.
bool modelsMedium(ShadingMode m);
// Which map the NormalMap mode uses for every channel.
enum class NormalMapChoice { Specular, Red, Green, Blue, Base };

bool parseShadingMode(const std::string& s, ShadingMode* out);
const char* shadingModeName(ShadingMode m);
std::string shadingModeNameList(); // "wavelength, normal-map, ... or hybrid"
bool parseNormalMapChoice(const std::string& s, NormalMapChoice* out);
const char* normalMapChoiceName(NormalMapChoice c);
std::string normalMapChoiceNameList();

// A material input: a constant, or a texture (index into the scene's texture
// list) whose first channel(s) give the value.
// Or a mesh primvar (a slot of the mesh's PrimvarChannels, read by a UsdPrimvarReader): where
// the mesh has none, the value is the reader's fallback.
struct FloatInput {
    float value = 0;
    int texture = -1;
    int channel = 0; // which texture or primvar channel (UsdUVTexture outputs r, g, b, a)
    int primvar = -1;
};
struct ColorInput {
    RGB value{0};
    int texture = -1;
    int primvar = -1;
};
enum class NormalSpace { Tangent, Object };
struct NormalInput {
    int texture = -1; // the texture's scale/bias must map texels to [-1, 1]
    NormalSpace space = NormalSpace::Tangent;
    float strength = 1; // glTF normalTexture.scale: scales the xy of the tangent-space normal
    bool present() const { return texture >= 0; }
    bool operator==(const NormalInput& o) const {
        return texture == o.texture && space == o.space && strength == o.strength;
    }
};

// A scalar height along the surface normal from a texture channel (the texture's own
// scale/bias applied first): height = (value - midlevel) * scale, in the mesh's object-space
// units. UsdPreviewSurface's inputs:displacement is such a texture with scale 1 and midlevel
// 0; glTF's DERMIS_materials_skin displacementTexture gives scale and midlevel.
struct DisplacementInput {
    int texture = -1;
    int channel = 0;
    float scale = 1;
    float midlevel = 0;
    bool present() const { return texture >= 0 && std::isfinite(scale) && scale != 0; }
};

enum class MaterialType { PreviewSurface, Skin };

// The one source of the skin material's defaults: MaterialDesc::defaultSkin(), the glTF
// loader, the Hydra translation and the preprocessor's assets read these, and a test checks
// usd_schemas/schema.usda against them.
namespace skin_defaults {
inline constexpr float kSpecularIntensity = 0.18f; // rho_s (d'Eon & Luebke 2007)
inline constexpr float kRoughness = 0.3f;          // Beckmann m (d'Eon & Luebke 2007)
inline constexpr float kIor = 1.4f;                // Schlick F0 0.028
inline constexpr float kRoughness2 = 0.6f;         // second Beckmann lobe (weight 0: off)
inline const RGB kAlbedo{0.63f, 0.42f, 0.34f};     // a light skin tone
} // namespace skin_defaults

// Scene units per millimetre, the scale of every subsurface distance. USD stages say theirs
// (metersPerUnit; Hydra's default 0.01, centimetres); glTF is in metres.
inline constexpr float kUsdDefaultUnitsPerMm = 0.1f;
inline constexpr float kGltfUnitsPerMm = 0.001f;
inline float unitsPerMmFromMetersPerUnit(double metersPerUnit) {
    return metersPerUnit > 0 && std::isfinite(metersPerUnit) ? float(0.001 / metersPerUnit)
                                                             : kUsdDefaultUnitsPerMm;
}

// Scattering parameters used by the subsurface comparison modes.
struct ScatteringParams {
    // Mean free path per channel in mm (Christensen-Burley / Chiang mapping from albedo), or
    // measured coefficients when `useCoefficients`.
    RGB meanFreePathMm{1.0f, 0.45f, 0.25f};
    bool useCoefficients = false;
    RGB sigmaSPrimeMm{0.74f, 0.88f, 1.01f}; // Jensen et al. 2001 Skin1
    RGB sigmaAMm{0.032f, 0.17f, 0.48f};
    float unitsPerMm = kUsdDefaultUnitsPerMm; // scene units per millimetre (front ends set it)
    // Relative index of a measured medium (useCoefficients): internal reflection at its
    // boundary. The albedo route is index-matched (see mediumFromMaterial).
    float eta = skin_defaults::kIor;
};

// The measured skins of Jensen et al. 2001 (TECHNIQUE section 6), per mm: "skin1" or
// "skin2" set useCoefficients and the coefficients; false for another name.
bool setMeasuredSkin(const std::string& name, ScatteringParams* p);

struct MaterialDesc {
    std::string name;
    MaterialType type = MaterialType::PreviewSurface;

    ColorInput diffuseColor{RGB(0.18f)}; // skin: diffuse albedo
    // An untextured diffuseColor is multiplied by the mesh's vertex colours (glTF's COLOR_0, the
    // primvar of kVertexColorSlot); UsdPreviewSurface ignores displayColor.
    bool tintByVertexColor = true;
    ColorInput emissiveColor{RGB(0)};
    FloatInput roughness{0.5f};
    FloatInput ior{1.5f};
    FloatInput opacity{1.0f};
    float opacityThreshold = 0;
    NormalInput normal;             // the ordinary normal map
    DisplacementInput displacement; // true relief, applied to the refined geometry

    // UsdPreviewSurface
    bool useSpecularWorkflow = false;
    ColorInput specularColor{RGB(0)};
    FloatInput metallic{0};
    FloatInput clearcoat{0};
    FloatInput clearcoatRoughness{0.01f};

    // Skin (wavelength-dependent normal maps)
    FloatInput specularIntensity{skin_defaults::kSpecularIntensity}; // rho_s
    NormalInput diffuseNormal[3];                                    // red, green, blue
    NormalInput specularNormal;
    float roughness2 = skin_defaults::kRoughness2; // second Beckmann lobe; weight 0 disables it
    float lobe2Weight = 0.0f;
    ScatteringParams scattering;
    // The asset's own choice of method (glTF `shadingMode`, USD `dermis:shadingMode`); a
    // render's ShadingOptions::mode overrides it.
    ShadingMode shadingMode = ShadingMode::Wavelength;

    bool doubleSided = true; // glTF's: false, the camera does not see the faces' backs

    static MaterialDesc defaultSkin();
    static MaterialDesc fallback(); // grey UsdPreviewSurface defaults
};

// Everything shading needs about the hit, in world space. ng and ns face wo.
struct ShadingContext {
    Vec3 p, wo, ng, ns;
    Vec3 tangent, bitangent; // tangent frame for normal maps (bitangent carries UV handedness)
    Mat3 normalToWorld{1};   // object-space normal maps: inverse transpose of the object's matrix
    Vec2 uv{0};
    float uvFootprint = 0; // texture filter width in uv units
    // The mesh's primvars at the point (the vertex colours among them).
    PrimvarPoint primvars;
};

struct ShadingOptions {
    // Set: every material renders in this mode (the comparison override of `dermis render
    // --mode`, the study and Hydra's dermis:shadingMode); unset: each material's own mode.
    std::optional<ShadingMode> mode;
    NormalMapChoice normalMapChoice = NormalMapChoice::Specular;
    // Only skin has a medium below its surface: a mode that models one (modelsMedium) leaves
    // every other material to its surface shading.
    ShadingMode modeFor(const MaterialDesc& m) const {
        const ShadingMode asked = mode.value_or(m.shadingMode);
        return m.type == MaterialType::Skin || !modelsMedium(asked) ? asked
                                                                    : ShadingMode::Wavelength;
    }
};

struct ShadedSurface {
    Bsdf bsdf;
    RGB emission{0};
    float opacity = 1;
    RGB baseColor{0}; // for the albedo AOV and the subsurface modes
};

// What the world prepares once per material (not part of the asset): the
// wavelength-dependent normal set packed into one texture, so the technique
// costs one look-up where the single-map baseline needs one too.
struct MaterialRuntime {
    TextureHandle packedNormals = -1; // specular (when packedHasSpecular), then red, green, blue
    bool packedHasSpecular = false;
    // Slot of each normal input in the packed set (-1: not in it): specular, red, green, blue.
    int slot(const MaterialDesc& m, const NormalInput* in) const;
    // The three diffuse maps hold the same texels: shade with one normal, no per-channel work.
    bool identicalDiffuseMaps = false;
};

// Packs a skin material's normal maps when it has distinct per-channel maps.
MaterialRuntime prepareMaterial(const MaterialDesc& m, TextureStore& store,
                                const std::vector<TextureRef>& refs,
                                const std::vector<TextureHandle>& textures);

// Translates material inputs into a Bsdf at one point. `textures` maps the
// material's texture indices to TextureStore handles.
void shadeSurface(const MaterialDesc& m, const TextureStore& store,
                  const std::vector<TextureHandle>& textures, const ShadingContext& ctx,
                  const ShadingOptions& options, ShadedSurface* out,
                  const MaterialRuntime* runtime = nullptr);

// Opacity only, without building a Bsdf (ctx's uv and primvars).
float evalOpacity(const MaterialDesc& m, const TextureStore& store,
                  const std::vector<TextureHandle>& textures, const ShadingContext& ctx);

// True when the three diffuse normal maps are the same input: then the
// per-channel path is skipped entirely.
bool hasDistinctChannelNormals(const MaterialDesc& m);

// Whether shading the material reads the surface's tangent frame: some normal map of it is in
// tangent space. Meshes whose materials all say no are built without tangents.
bool readsTangents(const MaterialDesc& m);

} // namespace dermis
