// The radial exit profile of the engine's own random walk (render/random_walk.h) in a flat
// half-space: isotropic phase, index-matched boundary, light entering at one point with a
// cosine-distributed direction, as the renderer enters skin. In mean free paths (r sigma_t) it
// depends on the single-scattering albedo alone, so one table serves every such medium:
// render/walk_profile_table.inc, simulated by `dermis-bench walk-table` (simulateWalkTable).
//
// Why not the dipole's profile: it is a diffusion fit of a different boundary, and it puts
// more of the light far away than the walk does (for the default skin's red, 55% beyond 2 mm
// against the walk's 40%). The hybrid mode approximates the walk, so it splits by the walk.
#pragma once

#include "medium.h"
#include "radial_profile.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace dermis {

// The table's grid: rows at x = sqrt(1 - albedo) = i / (kAlbedos - 1) (diffusion's scale, dense
// where the profile changes fastest), columns at radii log-spaced over [kMinRadius, kMaxRadius]
// mean free paths.
struct WalkTableGrid {
    static constexpr int kAlbedos = 33;
    static constexpr int kRadii = 65;
    static constexpr float kMinRadius = 1e-3f, kMaxRadius = 1e3f;
    // Longest walk followed (scattering events): albedo^k is below 1e-27 there for every row
    // but albedo 1, whose few longer walks are dropped.
    static constexpr int kMaxEvents = 1 << 16;
    static float albedoOfRow(int i);
    static float radiusOfColumn(int j);
};

struct WalkTable {
    std::vector<float> reflectance; // [kAlbedos]: the fraction of entering light that leaves
    std::vector<float> within;      // [kAlbedos][kRadii]: fraction of that within the radius
    int walks = 0;
    uint64_t seed = 0;
};

// Simulates `walks` walks (in parallel; the same table for any thread count) and tabulates
// them: every row from the same walks, each weighted by albedo^(scattering events).
WalkTable simulateWalkTable(int walks, uint64_t seed);
// The table as C++ source (render/walk_profile_table.inc).
std::string walkTableSource(const WalkTable& table);
// The committed table.
const WalkTable& committedWalkTable();

class WalkProfile final : public RadialProfile {
  public:
    // For a medium with an index-matched boundary (tabulates() says whether it is one).
    explicit WalkProfile(const Medium& m, const WalkTable& table = committedWalkTable());
    static bool tabulates(const Medium& m) { return m.eta == 1; }
    RGB rd(float r) const override;
    RGB fractionWithin(float radius) const override;
    RGB totalReflectance() const { return reflectance_; }

  private:
    std::array<std::array<float, WalkTableGrid::kRadii>, 3> within_;
    RGB reflectance_, sigmaT_;
};

} // namespace dermis
