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

std::shared_ptr<const dh::MeshResult> HdDermisImplicitMeshes::Get(int segments) {
    std::lock_guard<std::mutex> lock(_mutex);
    if (_mesh && _segments == segments) return _mesh;
    dh::MeshInput input = _input;
    input.implicitSurface.segments = segments;
    auto mesh = std::make_shared<dh::MeshResult>(dh::translateMesh(input));
    if (!_mesh) HdDermis::Warn(mesh->warnings); // the same for every tessellation
    _segments = segments;
    _mesh = std::move(mesh);
    return _mesh;
}

std::map<SdfPath, int>
HdDermisRenderParam::ImplicitSegments(const dermis::hydra::ImplicitView& view) const {
    std::lock_guard<std::mutex> lock(_mutex);
    std::map<SdfPath, int> out;
    for (const auto& [path, rec] : _mirror.meshes)
        if (rec.implicit)
            out[path] = dh::implicitSegments(rec.implicit->Shape(), rec.transforms, view);
    return out;
}

dermis::SceneDesc
HdDermisRenderParam::BuildScene(const TfTokenVector& renderTags,
                                const HdDermisSceneOptions& options,
                                const std::map<SdfPath, int>& implicitSegments,
                                std::map<std::string, int>* aovPrimvarSlots) const {
    std::lock_guard<std::mutex> lock(_mutex);
    dermis::SceneDesc scene;
    // The mirror's maps are ordered by path, so the scene (and with a fixed
    // seed, the image) does not depend on the order prims were synced in.
    std::map<SdfPath, int> materialIndex;
    dh::PrimvarSlots primvarSlots;
    for (const auto& [path, m] : _mirror.materials) {
        if (!m.valid) continue;
        dermis::MaterialDesc material = m.material;
        if (!m.unitsPerMmAuthored) material.scattering.unitsPerMm = options.unitsPerMm;
        materialIndex[path] =
            dh::appendMaterial(scene, material, m.textures, m.primvars, primvarSlots);
    }
    std::set<std::string> linkIds;
    for (const auto& [path, light] : _mirror.lights)
        linkIds.insert({light.lightLink, light.shadowLink});
    std::vector<std::string> linkWarnings;
    const dh::LightLinkGroups groups(linkIds, &linkWarnings);
    HdDermis::Warn(linkWarnings);
    std::map<std::tuple<float, float, float, float, bool, bool>, int> fallbacks;
    for (const auto& [path, rec] : _mirror.meshes) {
        if (!rec.visible || rec.transforms.empty()) continue;
        if (!renderTags.empty() &&
            std::find(renderTags.begin(), renderTags.end(), rec.renderTag) == renderTags.end())
            continue;
        // No edit comes between ImplicitSegments and this (both run on the render thread, which
        // edits stop); a surface missing from it would get the finest tessellation.
        const auto dicing = implicitSegments.find(path);
        const int segments =
            !rec.implicit ? 0
            : dicing != implicitSegments.end()
                ? dicing->second
                : dh::implicitSegments(rec.implicit->Shape(), rec.transforms, dh::ImplicitView{});
        const std::shared_ptr<const dh::MeshResult> translated =
            rec.implicit ? rec.implicit->Get(segments) : rec.mesh;
        if (!translated || !translated->renderable) continue;
        const dh::MeshResult& result = *translated;
        dermis::MeshDesc desc = result.mesh;
        // GeomSubsets' materials; a subset whose material is not in the scene has the mesh's.
        desc.faceMaterials = dh::faceMaterials(result, [&](const std::string& path) {
            auto it = materialIndex.find(SdfPath(path));
            return it != materialIndex.end() ? it->second : -1;
        });
        // The mesh's materials: its own (a bound one, else its fallback) and its subsets'. The
        // uv set is the one its own material reads, else (faces bound only through subsets)
        // the first subset material's; the primvars are those any of them reads.
        std::vector<const dh::MaterialResult*> reads;
        for (const std::string& subsetMaterial : result.subsetMaterials)
            if (auto it = _mirror.materials.find(SdfPath(subsetMaterial));
                it != _mirror.materials.end() && it->second.valid)
                reads.push_back(&it->second);
        auto mi = materialIndex.find(rec.material);
        dh::MaterialResult fallback;
        if (mi != materialIndex.end()) {
            desc.material = mi->second;
            reads.insert(reads.begin(), &_mirror.materials.at(rec.material));
        } else {
            const dh::MeshResult& mesh = result;
            const dermis::RGB c = mesh.displayColor;
            const auto key = std::make_tuple(c.x, c.y, c.z, mesh.displayOpacity,
                                             mesh.displayColorVaries, mesh.displayOpacityVaries);
            fallback = dh::fallbackMaterial(mesh);
            auto fi = fallbacks.find(key);
            if (fi == fallbacks.end())
                fi = fallbacks
                         .emplace(key, dh::appendMaterial(scene, fallback.material, {},
                                                          fallback.primvars, primvarSlots))
                         .first;
            desc.material = fi->second;
            reads.insert(reads.begin(), &fallback);
        }
        const std::string uvSet = reads.empty() ? "st" : reads.front()->uvPrimvar;
        if (const dh::UvSet* uv = dh::chooseUvSet(result, uvSet)) {
            desc.uvs = uv->uvs;
            desc.uvsFaceVarying = uv->faceVarying;
        }
        std::set<std::string> primvarNames = options.aovPrimvars;
        for (const dh::MaterialResult* material : reads)
            primvarNames.insert(material->primvars.begin(), material->primvars.end());
        std::vector<std::string> missing;
        desc.primvars = dh::meshPrimvars(result, primvarNames, primvarSlots, &missing);
        for (const std::string& name : missing)
            if (std::any_of(reads.begin(), reads.end(), [&](const dh::MaterialResult* m) {
                    return std::count(m->primvars.begin(), m->primvars.end(), name) > 0;
                }))
                dermis::logOnce(dermis::LogLevel::Warning, "primvar:" + path.GetString() + name,
                                "mesh '" + path.GetString() + "' has no usable primvar '" + name +
                                    "' that its material reads; the primvar reader's fallback is "
                                    "used");
        // The primvars are chosen here, by the materials: part of the mesh's cached identity.
        size_t chosen = std::hash<std::string>{}(uvSet);
        for (const std::string& name : primvarNames)
            chosen =
                dermis::hashCombine(chosen, dermis::hashCombine(std::hash<std::string>{}(name),
                                                                size_t(primvarSlots.slot(name))));
        desc.cacheSlot = rec.cacheSlot;
        // An implicit surface's tessellation is chosen here too, by the view.
        desc.cacheVersion =
            dermis::hashCombine(dermis::hashCombine(rec.cacheVersion, chosen), size_t(segments));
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
    if (aovPrimvarSlots) {
        aovPrimvarSlots->clear();
        for (const std::string& name : options.aovPrimvars)
            (*aovPrimvarSlots)[name] = primvarSlots.slot(name);
    }
    return scene;
}

PXR_NAMESPACE_CLOSE_SCOPE
