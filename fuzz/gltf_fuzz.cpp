// The glTF loader (JSON and GLB, DERMIS_materials_skin, KHR_texture_transform, cameras,
// KHR_lights_punctual) on arbitrary bytes, then the mesh builder on every mesh it produced.
#include "fuzz_common.h"

#include "render/gltf_loader.h"
#include "render/trimesh.h"

#include <filesystem>

using namespace dermis;

int dermisFuzzOneGltf(const uint8_t* data, size_t size) {
    fuzz::init();
    // External URIs resolve in an empty folder: nothing outside the input is read.
    static const std::string baseDir = [] {
        const std::string d = fuzz::scratchDir() + "/gltf-base";
        std::error_code ec;
        std::filesystem::create_directories(d, ec);
        return d;
    }();
    SceneDesc scene;
    const std::string err = loadGltfFromMemory(data, size, baseDir, GltfLoadOptions(), &scene);
    if (err.empty()) {
        for (const InstanceDesc& inst : scene.instances)
            if (inst.mesh < 0 || size_t(inst.mesh) >= scene.meshes.size())
                fuzz::fail("an instance of a mesh that does not exist");
        for (MeshDesc& m : scene.meshes) {
            // The file may ask for 8 levels (4^8 triangles per triangle): keep an input cheap.
            m.refineLevel = std::min(m.refineLevel, 2);
            fuzz::checkTriMesh(buildTriMesh(m), m.name);
        }
    }
    // Embedded images went to the texture cache; drop them so that files do not pile up.
    std::error_code ec;
    std::filesystem::remove_all(fuzz::scratchDir() + "/texture-cache", ec);
    fuzz::endInput();
    return 0;
}
