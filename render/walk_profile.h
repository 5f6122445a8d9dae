// The radial exit profile of the engine's own random walk (render/random_walk.h) in a flat
// half-space: isotropic phase, index-matched boundary, light entering at one point with a
// cosine-distributed direction, as the renderer enters skin. In mean free paths (r sigma_t) it
// depends on the single-scattering albedo alone, so one table serves every such medium:
// render/walk_profile_table.inc, simulated by `dermis-bench walk-table` (simulateWalkTable).
//
// The same walk in a slab of a given thickness, entering the top the same way, gives the
// light that crosses a thin part (an ear, a nostril's wing): the slab's transmittance T and its
// reflectance, lower than the half-space's, both tabulated over thickness in mean free paths.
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
    // The slab table's columns: thicknesses log-spaced over [kMinThickness, kMaxThickness] mean
    // free paths, each simulated with kSlabWalks walks of its own.
    static constexpr int kThicknesses = 41;
    static constexpr float kMinThickness = 1e-2f, kMaxThickness = 1e3f;
    static float thicknessOfColumn(int j);
};

struct WalkTable {
    std::vector<float> reflectance; // [kAlbedos]: the fraction of entering light that leaves
    std::vector<float> within;      // [kAlbedos][kRadii]: fraction of that within the radius
    // [kAlbedos][kThicknesses]: of the light entering a slab's top, the fractions that leave
    // through the top and through the bottom.
    std::vector<float> slabReflectance, slabTransmittance;
    int walks = 0, slabWalks = 0; // slabWalks: per thickness
    uint64_t seed = 0;
};

// Simulates `walks` walks in the half-space and `slabWalks` in each slab (in parallel; the same
// table for any thread count) and tabulates them: every row from the same walks, each weighted
// by albedo^(scattering events).
WalkTable simulateWalkTable(int walks, int slabWalks, uint64_t seed);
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
    // A slab `thickness` thick: the fraction of the light entering one face that leaves the
    // other, and that leaves where it entered.
    RGB slabTransmittance(float thickness) const;
    RGB slabReflectance(float thickness) const;
    // -dT/dr / (2 pi r), T the slab transmittance at thickness r: over the far face of a slab
    // (r = sqrt(rho^2 + thickness^2), r dr = rho d rho) it integrates to T(thickness).
    RGB transmissionDensity(float r) const override;
    // The slab reflectance over the half-space's, at the thickness whose transmittance is
    // `transmittance` (1 where that is no thicker than nothing transmits).
    RGB reflectanceKept(const RGB& transmittance) const override;

  private:
    using SlabRow = std::array<float, WalkTableGrid::kThicknesses>;
    // The row's value at `thickness` (scene units) in channel c, linear in log thickness.
    float slabAt(const SlabRow& row, float thickness, int c) const;
    std::array<std::array<float, WalkTableGrid::kRadii>, 3> within_;
    std::array<std::array<double, WalkTableGrid::kRadii - 1>, 3> rdSlope_; // rd r^2 per column
    std::array<float, 3> columnOffset_;                                    // the column of r = 1
    std::array<SlabRow, 3> slabR_, slabT_;
    std::array<std::array<double, WalkTableGrid::kThicknesses - 1>, 3> tdSlope_; // td r^2
    std::array<float, 3> thicknessOffset_; // the thickness column of r = 1
    RGB reflectance_, sigmaT_;
};

} // namespace dermis
