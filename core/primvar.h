// Values that material inputs read from the mesh by slot (USD primvars read by a
// UsdPrimvarReader, displayColor and displayOpacity, glTF's COLOR_0): stored per triangle corner
// and interpolated at a shading point only when a material reads them.
#pragma once

#include "core/math.h"

#include <vector>

namespace dermis {

// The slot of the mesh's vertex colours (glTF's COLOR_0): they tint an untextured diffuse colour
// (MaterialDesc::tintByVertexColor). Front ends number their other primvars from 1.
inline constexpr int kVertexColorSlot = 0;

// One primvar of a triangle mesh: four components per corner (fewer are padded with zeros).
struct PrimvarChannel {
    int slot = kVertexColorSlot;
    std::vector<Vec4> corners; // three per triangle
};

// The channels of one triangle at a point of it (barycentrics b1, b2).
struct PrimvarPoint {
    const std::vector<PrimvarChannel>* channels = nullptr;
    size_t corner = 0; // the triangle's first corner
    float b1 = 0, b2 = 0;
    // False (out untouched) when the mesh has no channel `slot`.
    bool read(int slot, Vec4* out) const {
        if (!channels || slot < 0) return false;
        for (const PrimvarChannel& ch : *channels)
            if (ch.slot == slot && corner + 2 < ch.corners.size()) {
                const Vec4* c = &ch.corners[corner];
                *out = (1 - b1 - b2) * c[0] + b1 * c[1] + b2 * c[2];
                return true;
            }
        return false;
    }
};

} // namespace dermis
