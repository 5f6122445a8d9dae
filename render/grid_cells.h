// Cells of a uniform grid over space, named by 63-bit keys (21 bits per axis): the focus grid
// of the irradiance caches and the hash grid of the hybrid mode's far irradiance.
#pragma once

#include "core/math.h"

#include <cstdint>

namespace dermis {

struct GridCells {
    float cellSize = 1;
    // Clamped to the key's 21 bits: huge (and non-finite) positions share the outermost cells
    // rather than overflow an int.
    glm::ivec3 cellOf(const Vec3& p) const {
        const Vec3 c = glm::clamp(glm::floor(p / cellSize), Vec3(-1048576.0f), Vec3(1048575.0f));
        return glm::ivec3(isFinite(c) ? c : Vec3(0));
    }
    static uint64_t key(const glm::ivec3& c) {
        return (uint64_t(uint32_t(c.x) & 0x1fffff) << 42) |
               (uint64_t(uint32_t(c.y) & 0x1fffff) << 21) | uint64_t(uint32_t(c.z) & 0x1fffff);
    }
};

} // namespace dermis
