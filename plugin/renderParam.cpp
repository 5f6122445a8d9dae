#include "renderParam.h"

#include "convert.h"

#include "core/log.h"
#include "core/rng.h"

#include <algorithm>
#include <functional>
#include <set>
#include <tuple>

PXR_NAMESPACE_OPEN_SCOPE

namespace dh = dermis::hydra;

dermis::SceneDesc HdDermisRenderParam::BuildScene(const TfTokenVector& renderTags,
                                                  const HdDermisSceneOptions& options) const {
    std::lock_guard<std::mutex> lock(_mutex);
    dermis::SceneDesc scene;
    // The mirror's maps are ordered by path, so the scene (and with a fixed
    // seed, the image) does not depend on the order prims were synced in.
    std::map<SdfPath, int> materialIndex;
    for (const auto& [path, m] : _mirror.materials) {
        if (!m.valid) continue;
        dermis::MaterialDesc material = m.material;
        if (!m.unitsPerMmAuthored) material.scattering.unitsPerMm = options.unitsPerMm;
        materialIndex[path] = dh::appendMaterial(scene, material, m.textures);
    }
    std::set<std::string> linkIds;
    for (const auto& [path, light] : _mirror.lights)
        linkIds.insert({light.lightLink, light.shadowLink});
    std::vector<std::string> linkWarnings;
    const dh::LightLinkGroups groups(linkIds, &linkWarnings);
    HdDermis::Warn(linkWarnings);
    std::map<std::tuple<float, float, float, float>, int> fallbacks;
    for (const auto& [path, rec] : _mirror.meshes) {
        if (!rec.visible || !rec.mesh || !rec.mesh->renderable || rec.transforms.empty()) continue;
        if (!renderTags.empty() &&
            std::find(renderTags.begin(), renderTags.end(), rec.renderTag) == renderTags.end())
            continue;
        dermis::MeshDesc desc = rec.mesh->mesh;
        // GeomSubsets' materials; a subset whose material is not in the scene has the mesh's.
        desc.faceMaterials = dh::faceMaterials(*rec.mesh, [&](const std::string& path) {
            auto it = materialIndex.find(SdfPath(path));
            return it != materialIndex.end() ? it->second : -1;
        });
        // The primvars the mesh's material reads (its uv set, its colour primvar), else (faces
        // bound only through subsets) the first subset material's.
        const dh::MaterialResult* reads = nullptr;
        for (const std::string& path : rec.mesh->subsetMaterials)
            if (auto it = _mirror.materials.find(SdfPath(path));
                it != _mirror.materials.end() && it->second.valid) {
                reads = &it->second;
                break;
            }
        auto mi = materialIndex.find(rec.material);
        if (mi != materialIndex.end()) {
            desc.material = mi->second;
            reads = &_mirror.materials.at(rec.material);
        } else {
            const dermis::RGB c = rec.mesh->displayColor;
            const auto key = std::make_tuple(c.x, c.y, c.z, rec.mesh->displayOpacity);
            auto fi = fallbacks.find(key);
            if (fi == fallbacks.end()) {
                scene.materials.push_back(dh::fallbackMaterial(c, rec.mesh->displayOpacity));
                fi = fallbacks.emplace(key, int(scene.materials.size()) - 1).first;
            }
            desc.material = fi->second;
        }
        const std::string uvSet = reads ? reads->uvPrimvar : "st";
        if (const dh::UvSet* uv = dh::chooseUvSet(*rec.mesh, uvSet)) {
            desc.uvs = uv->uvs;
            desc.uvsFaceVarying = uv->faceVarying;
        }
        const std::string colorSet = reads ? reads->colorPrimvar : "";
        if (!colorSet.empty()) {
            if (const dh::ColorSet* colors = dh::chooseColorSet(*rec.mesh, colorSet)) {
                desc.displayColor = colors->colors;
                desc.colorsFaceVarying = colors->faceVarying;
            } else {
                dermis::logOnce(
                    dermis::LogLevel::Warning, "colorset:" + path.GetString() + colorSet,
                    "mesh '" + path.GetString() + "' has no usable primvar '" + colorSet +
                        "' for its material's diffuseColor; the primvar "
                        "reader's fallback is used");
                desc.displayColor = {reads->colorFallback};
                desc.colorsFaceVarying = false;
            }
        }
        // The primvars are chosen here, by the material: part of the mesh's cached identity.
        desc.cacheSlot = rec.cacheSlot;
        desc.cacheVersion = dermis::hashCombine(
            rec.cacheVersion, dermis::hashCombine(std::hash<std::string>{}(uvSet),
                                                  std::hash<std::string>{}(colorSet)));
        const int meshIndex = int(scene.meshes.size());
        scene.meshes.push_back(std::move(desc));
        for (size_t i = 0; i < rec.transforms.size(); ++i) {
            dermis::InstanceDesc inst;
            inst.mesh = meshIndex;
            inst.transform = rec.transforms[i];
            inst.doubleSided = rec.doubleSided;
            inst.primId = rec.primId;
            inst.instanceId = uint32_t(i);
            inst.lightGroups = groups.groupsOf(rec.categories);
            if (i < rec.instanceCategories.size())
                inst.lightGroups |= groups.groupsOf(rec.instanceCategories[i]);
            scene.instances.push_back(inst);
        }
    }
    for (const auto& [path, light] : _mirror.lights) {
        scene.lights.push_back(light.light);
        scene.lights.back().lightLinkGroup = groups.group(light.lightLink);
        scene.lights.back().shadowLinkGroup = groups.group(light.shadowLink);
        if (light.light.type == dermis::LightType::Dome)
            scene.lights.back().visibleToCamera = options.domeVisibleToCamera;
    }
    return scene;
}

PXR_NAMESPACE_CLOSE_SCOPE
