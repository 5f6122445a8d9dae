#include "light.h"

#include "convert.h"
#include "renderParam.h"

#include "pxr/imaging/hd/sceneDelegate.h"
#include "pxr/imaging/hd/tokens.h"

PXR_NAMESPACE_OPEN_SCOPE

void HdDermisLight::Sync(HdSceneDelegate* sceneDelegate, HdRenderParam* renderParam,
                         HdDirtyBits* dirtyBits) {
    const SdfPath& id = GetId();
    if (!(*dirtyBits & (DirtyTransform | DirtyParams | DirtyInstancer | DirtyCollection))) {
        *dirtyBits = Clean;
        return;
    }
    _UpdateInstancer(sceneDelegate, dirtyBits);
    const bool visible = sceneDelegate->GetVisible(id);
    dermis::hydra::LightInput in;
    in.name = id.GetString();
    in.type = _type;
    in.transform = HdDermis::ToMatrix(sceneDelegate->GetTransform(id));
    static const TfToken params[] = {HdLightTokens->intensity,
                                     HdLightTokens->exposure,
                                     HdLightTokens->color,
                                     HdLightTokens->colorTemperature,
                                     HdLightTokens->enableColorTemperature,
                                     HdLightTokens->normalize,
                                     HdLightTokens->radius,
                                     HdLightTokens->width,
                                     HdLightTokens->height,
                                     HdLightTokens->angle,
                                     HdLightTokens->length,
                                     HdLightTokens->textureFile};
    for (const TfToken& p : params) {
        const VtValue v = sceneDelegate->GetLightParamValue(id, p);
        if (!v.IsEmpty()) in.params[p.GetString()] = HdDermis::ToParamValue(v);
    }
    dermis::hydra::LightResult result = dermis::hydra::translateLight(in);
    if (visible) HdDermis::Warn(result.warnings);
    HdDermisLightRecord rec;
    rec.light = result.light;
    // Light linking: the ids of the light's collections (empty: every prim), as the scene
    // delegate or the light-linking scene index names them.
    auto collection = [&](const TfToken& name) {
        const VtValue v = sceneDelegate->GetLightParamValue(id, name);
        return v.IsHolding<TfToken>() ? v.UncheckedGet<TfToken>().GetString() : std::string();
    };
    rec.lightLink = collection(HdTokens->lightLink);
    rec.shadowLink = collection(HdTokens->shadowLink);
    static_cast<HdDermisRenderParam*>(renderParam)->EditScene([&](HdDermisSceneMirror& scene) {
        if (visible)
            scene.lights[id] = std::move(rec);
        else
            scene.lights.erase(id); // invisible lights are not in the scene
    });
    *dirtyBits = Clean;
}

void HdDermisLight::Finalize(HdRenderParam* renderParam) {
    static_cast<HdDermisRenderParam*>(renderParam)->EditScene([&](HdDermisSceneMirror& scene) {
        scene.lights.erase(GetId());
    });
}

PXR_NAMESPACE_CLOSE_SCOPE
