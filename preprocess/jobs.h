// The preprocessor's commands as library calls (the CLI only parses
// arguments): each resolves its inputs, refuses to write over them, skips the
// work when a manifest says the outputs are up to date, validates everything
// before writing anything, writes its outputs atomically and then its manifest.
#pragma once

#include "asset.h"
#include "imageset.h"
#include "photometric.h"
#include "progress.h"

#include <optional>
#include <string>
#include <vector>

namespace dermis {

struct JobOutcome {
    bool ok = false;
    bool skipped = false;             // outputs were up to date
    std::vector<std::string> errors;  // one line each
    std::vector<std::string> written; // output paths, the manifest last
};

// Output names in the output folder (extension .exr, or .png with png16):
//   normal_r, normal_g, normal_b, normal_specular, albedo_diffuse,
//   albedo_specular, measured (R, G, B, specular: 1 measured, 0 fallback),
//   manifest.json. The specular ones only with a parallel set.
struct PhotometricJob {
    std::string inputDir; // searched by the naming convention of imageset.h
    ImageSetPaths paths;  // non-empty entries override what inputDir gives
    std::string outputDir;
    std::string colorSpace; // "" = sRGB for 8/16-bit files, linear for float
    PhotometricParams params;
    // Unset: 0.999 when a photograph came from an integer file (its ceiling
    // after linearisation is 1), no clip test for float files.
    std::optional<float> clipLevel;
    bool png16 = false;
    bool force = false; // ignore the manifest and recompute
};
JobOutcome runPhotometricJob(const PhotometricJob& job, const ProgressFn& progress = {});

// The synthetic routes of TECHNIQUE section 3. "convolution": the detail map blurred with
// skinProfile(). "simulate": the map's relief as a patch of skin rendered by the random walk
// under the four gradient patterns, then photometric stereo (simulate.h); its manifest reports
// the angle per channel to the convolution with the walk's own measured profile (the oracle).
// Outputs normal_r, normal_g, normal_b (.exr or .png) and manifest.json.
// "simulate" with `mesh` instead of a normal map renders the whole (closed) glTF mesh in its
// UV space (simulateMeshCapture) and writes tangent-space maps.
struct SynthesizeJob {
    std::string route = "convolution";
    std::string normalMap; // texture-space detail normals
    std::string chartMap;  // optional (convolution only)
    float texelMm = 0.0f;
    int samplesPerTexel = 512; // simulate
    uint64_t seed = 1;         // simulate
    std::string mesh;          // simulate: a glTF mesh instead of a normal map
    int size = 256;            // simulate with a mesh: the maps' width and height
    float unitsPerMm = 0.001f; // simulate with a mesh: glTF is in metres
    std::string outputDir;
    bool png16 = false;
    bool force = false;
};
JobOutcome runSynthesizeJob(const SynthesizeJob& job, const ProgressFn& progress = {});

// Low-frequency fusion. `output` ends in .exr (float) or .png (16-bit,
// 0.5 n + 0.5); its manifest is written beside it as <stem>.manifest.json.
struct FuseJob {
    std::string measured, meshNormals, chartMap; // chartMap optional
    float sigma = 0.0f;
    std::string output;
    bool force = false;
};
JobOutcome runFuseJob(const FuseJob& job, const ProgressFn& progress = {});

// Path of the manifest that runFuseJob writes for `output`.
std::string fuseManifestPath(const std::string& output);

// Bakes a glTF mesh into its UV space (bake.h). Outputs in the output folder:
// normal_mesh (.exr, or .png with png16), and always float EXR: position,
// tangent, curvature, charts (-1 = empty); manifest.json. `meshName` picks one
// mesh; empty: every mesh with uvs, placed in world space, into one atlas.
// With `source`, the normals and positions come from that mesh instead (a finer scan in the
// same space), projected with projectFromSource() from `maxDistance` (scene units; 0: 16
// texels) along the mesh's normals.
struct BakeJob {
    std::string mesh, meshName, outputDir;
    std::string source;
    float maxDistance = 0;
    int width = 1024, height = 1024, padding = 4;
    bool png16 = false;
    bool force = false;
};
JobOutcome runBakeJob(const BakeJob& job, const ProgressFn& progress = {});

// An asset that renders the maps (asset.h): `outputGltf` (.gltf) and, when
// given, `outputUsda` (.usda); a manifest <gltf stem>.manifest.json beside it.
// `maps` entries override what `mapsDir` holds by the preprocessor's names.
struct AssetJob {
    std::string mesh, mapsDir, outputGltf, outputUsda;
    SkinAssetMaps maps;
    SkinAssetParams params;
    bool force = false;
};
JobOutcome runAssetJob(const AssetJob& job);

} // namespace dermis
