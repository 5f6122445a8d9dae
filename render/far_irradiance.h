// The hybrid mode's far irradiance over a surface (IrradianceTree::farIrradiance), computed
// once at each sample of an irradiance cache and interpolated between the samples: a shading
// point costs a few look-ups in a hash grid where the octree walk costs hundreds of nodes.
// The far irradiance is the mean over a profile that reaches millimetres beyond the near
// radius, so it varies slowly over the surface and interpolation at the samples' spacing
// loses little of it.
#pragma once

#include "dipole.h"

#include <cstdint>
#include <vector>

namespace dermis {

// What the hybrid mode keeps at a cache sample (HybridMethod): the far irradiance on its side
// (IrradianceTree::FarLight::beyond), the exitance of light that crossed a thin part to reach
// it, and the share of the reflectance the part keeps, being that thin.
struct FarValue {
    RGB beyond{0}, transmitted{0}, kept{1};
};

class FarIrradianceField {
  public:
    // Each sample's support is a sphere of kSupport times its spacing (sqrt of its area): on
    // a surface sampled at random with one sample per spacing squared, a point then has about
    // pi kSupport^2 (5) samples within reach, and none with a probability of e^-5.
    static constexpr float kSupport = 1.25f;

    // `value[i]` belongs to `samples[i]`. Samples without a normal, or with a non-finite
    // position, value or area, are left out.
    FarIrradianceField(const std::vector<IrradianceSample>& samples,
                       const std::vector<FarValue>& value);

    // The mean of the values of the samples whose support holds x and whose normal is within
    // 60 degrees of n, weighted by (1 - d^2 / r^2)^2 and by the agreement of the normals (so
    // the far side of a thin part, facing the other way, never counts). The finest samples
    // that reach x are used. False where none does: the caller computes the value itself.
    bool interpolate(const Vec3& x, const Vec3& n, FarValue* out) const;

    size_t size() const;
    size_t bytes() const;

  private:
    // A sample's support, what a look-up tests for each of the ~30 samples in its cells; its
    // value is kept apart (Level::values), read for the ~5 that reach x.
    struct Entry {
        Vec3 p;
        float invRadius2;
        Vec3 n;
    };
    // One level of sample spacing: its entries sorted by cell, and an open-addressing table
    // from a cell's key to its range of entries. A cell is twice the largest support radius,
    // so the samples that reach x lie in the 2 x 2 x 2 cells nearest it.
    struct Level {
        float cellSize = 0;
        std::vector<Entry> entries;
        std::vector<FarValue> values; // by entry
        struct Slot {
            uint64_t key = kEmpty;
            uint32_t first = 0, count = 0;
        };
        static constexpr uint64_t kEmpty = ~uint64_t(0); // no cell key has bit 63 set
        std::vector<Slot> table;                         // size a power of two
        void build(const std::vector<Entry>& all, const std::vector<FarValue>& allValues,
                   float maxRadius);
        const Slot* find(uint64_t key) const;
        // Adds the level's weighted values at x; returns the weight added.
        float gather(const Vec3& x, const Vec3& n, FarValue* sum) const;
    };
    Level fine_, coarse_; // supports up to twice the finest, and the rest
};

} // namespace dermis
