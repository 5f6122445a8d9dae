#include "material.h"

#include "convert.h"
#include "renderParam.h"

#include "pxr/imaging/hd/sceneDelegate.h"

PXR_NAMESPACE_OPEN_SCOPE

dermis::hydra::NetworkDesc HdDermisDescribeNetwork(const HdMaterialNetwork2& network,
                                                   const SdfPath& materialId) {
    dermis::hydra::NetworkDesc desc;
    desc.name = materialId.GetString();
    for (const auto& [path, node] : network.nodes) {
        dermis::hydra::ShaderNode& n = desc.nodes[path.GetString()];
        n.id = node.nodeTypeId.GetString();
        for (const auto& [name, value] : node.parameters)
            n.params[name.GetString()] = HdDermis::ToParamValue(value);
        for (const auto& [input, connections] : node.inputConnections)
            if (!connections.empty())
                n.connections[input.GetString()] = {
                    connections.front().upstreamNode.GetString(),
                    connections.front().upstreamOutputName.GetString()};
    }
    auto surface = network.terminals.find(HdMaterialTerminalTokens->surface);
    if (surface != network.terminals.end()) desc.surface = surface->second.upstreamNode.GetString();
    return desc;
}

void HdDermisMaterial::Sync(HdSceneDelegate* sceneDelegate, HdRenderParam* renderParam,
                            HdDirtyBits* dirtyBits) {
    if (*dirtyBits & (DirtyResource | DirtyParams)) {
        const SdfPath& id = GetId();
        const VtValue resource = sceneDelegate->GetMaterialResource(id);
        dermis::hydra::NetworkDesc desc;
        desc.name = id.GetString();
        if (resource.IsHolding<HdMaterialNetworkMap>())
            desc = HdDermisDescribeNetwork(
                HdConvertToHdMaterialNetwork2(resource.UncheckedGet<HdMaterialNetworkMap>()), id);
        // An empty network (e.g. a terminal unknown to Sdr) translates to an
        // invalid result: its meshes get the displayColor fallback.
        dermis::hydra::MaterialResult result = dermis::hydra::translateMaterialNetwork(desc);
        HdDermis::Warn(result.warnings);
        static_cast<HdDermisRenderParam*>(renderParam)->EditScene([&](HdDermisSceneMirror& scene) {
            scene.materials[id] = std::move(result);
        });
    }
    *dirtyBits = Clean;
}

void HdDermisMaterial::Finalize(HdRenderParam* renderParam) {
    static_cast<HdDermisRenderParam*>(renderParam)->EditScene([&](HdDermisSceneMirror& scene) {
        scene.materials.erase(GetId());
    });
}

PXR_NAMESPACE_CLOSE_SCOPE
