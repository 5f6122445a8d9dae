// The state that Hydra prims edit and the render thread reads: a mirror of
// the scene in engine terms (one record per prim, by path), guarded by the
// rule that every edit first stops the render thread. The scene version tells
// the render thread that its World is stale; the restart version asks for a
// new render without a new World (render buffers, Restart()).
#pragma once

#include "translate.h"

#include "core/clock.h"

#include "pxr/imaging/hd/renderDelegate.h"
#include "pxr/imaging/hd/renderThread.h"
#include "pxr/pxr.h"
#include "pxr/usd/sdf/path.h"

#include <atomic>
#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>

PXR_NAMESPACE_OPEN_SCOPE

// An implicit surface's meshes, tessellated when a render needs them, for its view
// (dermis::hydra::implicitSegments): the last one is kept, so that a camera that stays within
// its tessellation's range reuses it. Its translation's warnings are given once.
class HdDermisImplicitMeshes {
  public:
    explicit HdDermisImplicitMeshes(dermis::hydra::MeshInput input) : _input(std::move(input)) {}
    const dermis::hydra::ImplicitSurfaceInput& Shape() const { return _input.implicitSurface; }
    std::shared_ptr<const dermis::hydra::MeshResult> Get(int segments);

  private:
    std::mutex _mutex;
    dermis::hydra::MeshInput _input;
    int _segments = 0;
    std::shared_ptr<const dermis::hydra::MeshResult> _mesh;
};

struct HdDermisMeshRecord {
    std::shared_ptr<const dermis::hydra::MeshResult>
        mesh; // shared: transform edits copy no geometry; null for an implicit surface
    std::shared_ptr<HdDermisImplicitMeshes> implicit; // an implicit surface's, or null
    std::vector<dermis::Mat4> transforms;             // object to world, one per instance
    uint64_t cacheSlot = 0;                           // the prim, for the renderer's GeometryCache
    uint64_t cacheVersion = 0;                        // bumped whenever `mesh` is translated again
    uint32_t primId = 0;
    SdfPath material;
    TfToken renderTag;
    bool visible = true;
    bool doubleSided = false;
    std::vector<std::string> categories; // light linking: the collections the prim is in
    // Per instance (as `transforms`), the collections that instance is in too; empty: none.
    std::vector<std::vector<std::string>> instanceCategories;
};

struct HdDermisLightRecord {
    dermis::LightDesc light;
    std::string lightLink, shadowLink; // collection ids; "": every prim
};

struct HdDermisSceneMirror {
    std::map<SdfPath, HdDermisMeshRecord> meshes;
    std::map<SdfPath, dermis::hydra::MaterialResult> materials;
    std::map<SdfPath, HdDermisLightRecord> lights;
};

// What render settings change in the scene itself (not in how it is rendered).
struct HdDermisSceneOptions {
    bool domeVisibleToCamera = true;
    // The stage's scale (dermis:metersPerUnit, which dermis-hdrender sets from the stage's
    // metersPerUnit): skin materials that do not author dermis:unitsPerMm scatter in it.
    float unitsPerMm = dermis::kUsdDefaultUnitsPerMm;
    // The primvars that AOVs show ("primvars:NAME"): every mesh that has one carries it.
    std::set<std::string> aovPrimvars;
    bool operator==(const HdDermisSceneOptions& o) const {
        return domeVisibleToCamera == o.domeVisibleToCamera && unitsPerMm == o.unitsPerMm &&
               aovPrimvars == o.aovPrimvars;
    }
    bool operator!=(const HdDermisSceneOptions& o) const { return !(*this == o); }
};

class HdDermisRenderParam final : public HdRenderParam {
  public:
    explicit HdDermisRenderParam(HdRenderThread* thread) : _thread(thread) {}

    // Stops the render (waiting for the render thread to leave the engine),
    // applies `edit` to the mirror under its lock, and marks the World stale.
    // Safe to call from parallel rprim Syncs.
    template <class Edit> void EditScene(Edit&& edit) {
        StopRender();
        std::lock_guard<std::mutex> lock(_mutex);
        if (!_editsSince) _editsSince = std::chrono::steady_clock::now();
        edit(_mirror);
        ++_sceneVersion;
    }
    // Seconds since the first edit that no render has started from yet (Hydra's sync of the
    // prims, up to the render pass that calls this), and none again until the next edit.
    double TakeSyncSeconds() {
        std::lock_guard<std::mutex> lock(_mutex);
        if (!_editsSince) return 0;
        const double s = dermis::secondsSince(*_editsSince);
        _editsSince.reset();
        return s;
    }

    // Stops the render thread: the engine's passes poll the cancel flag, so
    // this returns within one tile of work (or one World build). The flag is
    // cleared only once the thread has stopped, so a render whose callback
    // was just starting still sees it.
    void StopRender() {
        _cancel = true;
        _thread->StopRender();
        _cancel = false;
    }
    // Asks the next render pass Execute to start again from zero samples.
    void RequestRestart() { ++_restartVersion; }
    const std::atomic<bool>* CancelFlag() const { return &_cancel; }

    int GetSceneVersion() const { return _sceneVersion.load(); }
    int GetRestartVersion() const { return _restartVersion.load(); }

    // The engine scene for the current mirror: visible meshes whose render
    // tag is in `renderTags` (all when empty), their materials (or a
    // displayColor fallback), and the lights; implicit surfaces in the segments
    // ImplicitSegments chose. `aovPrimvarSlots`, when given, gets the scene slot of each of
    // options.aovPrimvars.
    dermis::SceneDesc BuildScene(const TfTokenVector& renderTags,
                                 const HdDermisSceneOptions& options,
                                 const std::map<SdfPath, int>& implicitSegments,
                                 std::map<std::string, int>* aovPrimvarSlots = nullptr) const;
    // The segments around the axis of every implicit surface for `view`, by prim: a World
    // built for other ones is stale.
    std::map<SdfPath, int> ImplicitSegments(const dermis::hydra::ImplicitView& view) const;

  private:
    HdRenderThread* _thread;
    mutable std::mutex _mutex;
    HdDermisSceneMirror _mirror;
    std::optional<std::chrono::steady_clock::time_point> _editsSince;
    std::atomic<int> _sceneVersion{0};
    std::atomic<int> _restartVersion{0};
    std::atomic<bool> _cancel{false};
};

PXR_NAMESPACE_CLOSE_SCOPE
