#include "primitives.h"

#include <algorithm>
#include <cmath>

namespace dermis {

MeshDesc makeSphere(float radius, int segments, int rings) {
    MeshDesc m;
    m.name = "sphere";
    segments = std::max(segments, 3);
    rings = std::max(rings, 2);
    for (int j = 0; j <= rings; ++j) {
        const float v = float(j) / rings, theta = v * kPi;
        for (int i = 0; i <= segments; ++i) {
            // The seam's two columns get bit-identical positions (welded before subdivision).
            const float u = float(i) / segments, phi = float(i % segments) / segments * kTwoPi;
            Vec3 n(std::sin(theta) * std::cos(phi), std::cos(theta),
                   -std::sin(theta) * std::sin(phi));
            if (j == 0 || j == rings) n = Vec3(0, j == 0 ? 1 : -1, 0); // exact, shared poles
            m.positions.push_back(n * radius);
            m.normals.push_back(n);
            m.uvs.push_back(Vec2(u, 1 - v));
        }
    }
    const int row = segments + 1;
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < segments; ++i) {
            const int a = j * row + i, b = a + 1, c = a + row, d = c + 1;
            // Skip the degenerate triangles at the poles.
            if (j != 0) {
                m.faceVertexCounts.push_back(3);
                m.faceVertexIndices.insert(m.faceVertexIndices.end(), {a, c, b});
            }
            if (j != rings - 1) {
                m.faceVertexCounts.push_back(3);
                m.faceVertexIndices.insert(m.faceVertexIndices.end(), {b, c, d});
            }
        }
    return m;
}

MeshDesc makePlane(float size, int n) {
    MeshDesc m;
    m.name = "plane";
    n = std::max(n, 1);
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
            const float u = float(i) / n, v = float(j) / n;
            m.positions.push_back(Vec3((u - 0.5f) * size, (v - 0.5f) * size, 0));
            m.normals.push_back(Vec3(0, 0, 1));
            m.uvs.push_back(Vec2(u, v));
        }
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const int a = j * (n + 1) + i;
            m.faceVertexCounts.push_back(4);
            m.faceVertexIndices.insert(m.faceVertexIndices.end(), {a, a + 1, a + n + 2, a + n + 1});
        }
    return m;
}

MeshDesc makeBox(float h, bool flatNormals) {
    MeshDesc m;
    m.name = "box";
    for (int i = 0; i < 8; ++i)
        m.positions.push_back(Vec3(i & 1 ? h : -h, i & 2 ? h : -h, i & 4 ? h : -h));
    // Counter-clockwise seen from outside.
    const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                             {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
    for (const auto& f : faces) {
        m.faceVertexCounts.push_back(4);
        m.faceVertexIndices.insert(m.faceVertexIndices.end(), f, f + 4);
        if (flatNormals) {
            const Vec3 n = glm::normalize(glm::cross(m.positions[f[1]] - m.positions[f[0]],
                                                     m.positions[f[2]] - m.positions[f[0]]));
            m.normals.insert(m.normals.end(), 4, n);
        }
    }
    m.normalsFaceVarying = flatNormals;
    return m;
}

namespace {
constexpr double kHalfPiD = 1.57079632679489661923;

// A chord error as the functions below take it: not positive or not finite is 1e-4, at most 1.
float usableChordError(float chordError) {
    return std::isfinite(chordError) && chordError > 0 ? std::min(chordError, 1.0f) : 1e-4f;
}
} // namespace

int circleSegmentsForChordError(float chordError, int maxSegments) {
    // Sagitta of a segment spanning angle a: r (1 - cos(a / 2)).
    const double e = usableChordError(chordError);
    const double n = std::ceil(2 * kHalfPiD / std::acos(1.0 - e));
    // A multiple of 4 keeps the outline symmetric about both axes of the cross section.
    const int lo = 8, hi = std::max(lo, maxSegments - maxSegments % 4);
    const int segments = int(std::min(n, double(hi)));
    return std::clamp((segments + 3) / 4 * 4, lo, hi);
}

namespace {

// A point of a shape's profile in the (r, z) half-plane, with the outward normal there.
struct ProfilePoint {
    float r, z, nr, nz;
};
using ProfilePiece = std::vector<ProfilePoint>; // smooth: one normal per point

// An arc of the circle of `radius` about (0, zCentre) from latitude a0 to a1 (radians, -pi/2
// at the bottom pole), in steps of at most `step`, appended to `piece` (its first point when
// `first`).
void appendArc(ProfilePiece& piece, float radius, float zCentre, double a0, double a1, double step,
               bool first) {
    const int n = std::max(1, int(std::ceil((a1 - a0) / step - 1e-9)));
    for (int k = first ? 0 : 1; k <= n; ++k) {
        const double a = a0 + (a1 - a0) * k / n;
        float c = float(std::cos(a)), s = float(std::sin(a));
        if (k == 0 && a0 <= -kHalfPiD) c = 0, s = -1; // exact poles
        if (k == n && a1 >= kHalfPiD) c = 0, s = 1;
        piece.push_back({radius * c, zCentre + radius * s, c, s});
    }
}

// The profile pieces of a shape, from the bottom of the axis to its top.
std::vector<ProfilePiece> profileOf(const RevolvedShape& shape, double step) {
    const float rb = shape.radiusBottom, rt = shape.radiusTop, h = shape.height;
    std::vector<ProfilePiece> pieces;
    switch (shape.kind) {
    case RevolvedShape::Kind::Sphere: {
        pieces.emplace_back();
        appendArc(pieces.back(), rb, 0, -kHalfPiD, kHalfPiD, step, true);
        break;
    }
    case RevolvedShape::Kind::Cylinder: {
        // The side's outward normal is perpendicular to its slope.
        const float len = std::hypot(h, rb - rt);
        const float nr = len > 0 ? h / len : 1, nz = len > 0 ? (rb - rt) / len : 0;
        if (rb > 0) pieces.push_back({{0, -h / 2, 0, -1}, {rb, -h / 2, 0, -1}});
        if (h > 0) pieces.push_back({{rb, -h / 2, nr, nz}, {rt, h / 2, nr, nz}});
        if (rt > 0) pieces.push_back({{rt, h / 2, 0, 1}, {0, h / 2, 0, 1}});
        break;
    }
    case RevolvedShape::Kind::Capsule: {
        // Caps centred below and above the ends of the side, of the radii that make the side
        // tangent to both at its ends (the latitude of the join is atan of the side's slope).
        const float slope = h > 0 ? (rb - rt) / h : 0;
        const float r0 = rb * std::sqrt(1 + slope * slope), r1 = rt * std::sqrt(1 + slope * slope);
        const float z0 = -h / 2 - slope * rb, z1 = h / 2 - slope * rt;
        const double join = std::atan(double(slope));
        pieces.emplace_back();
        appendArc(pieces.back(), r0, z0, -kHalfPiD, join, step, true);
        // The side is the step from the bottom cap's last point to the top cap's first.
        appendArc(pieces.back(), r1, z1, join, kHalfPiD, step, h > 0 || rb != rt);
        break;
    }
    }
    return pieces;
}

} // namespace

int revolvedShapeSegments(float chordError, int maxSegments) {
    return circleSegmentsForChordError(usableChordError(chordError) / 2, maxSegments);
}

MeshDesc makeRevolvedShape(const RevolvedShape& shape, float chordError, int maxSegments) {
    return makeRevolvedShape(shape, revolvedShapeSegments(chordError, maxSegments));
}

MeshDesc makeRevolvedShape(const RevolvedShape& shape, int segments) {
    MeshDesc m;
    m.name = "revolved shape";
    segments = std::max(8, (segments + 3) / 4 * 4);
    const double step = 4 * kHalfPiD / segments;
    const std::vector<ProfilePiece> pieces = profileOf(shape, step);
    // The seam's two columns get bit-identical positions (welded before refinement).
    std::vector<Vec2> around(size_t(segments) + 1);
    for (int i = 0; i <= segments; ++i)
        around[size_t(i)] =
            Vec2(float(std::cos(step * (i % segments))), float(std::sin(step * (i % segments))));
    // v is the length along the whole profile, as a fraction.
    double total = 0;
    for (const ProfilePiece& piece : pieces)
        for (size_t k = 1; k < piece.size(); ++k)
            total += std::hypot(piece[k].r - piece[k - 1].r, piece[k].z - piece[k - 1].z);
    double along = 0;
    for (const ProfilePiece& piece : pieces) {
        const int base = int(m.positions.size()), row = segments + 1;
        for (size_t k = 0; k < piece.size(); ++k) {
            if (k > 0)
                along += std::hypot(piece[k].r - piece[k - 1].r, piece[k].z - piece[k - 1].z);
            const ProfilePoint& p = piece[k];
            const float v = total > 0 ? float(along / total) : 0;
            for (int i = 0; i <= segments; ++i) {
                const float c = around[size_t(i)].x, s = around[size_t(i)].y;
                m.positions.push_back(Vec3(p.r * c, p.r * s, p.z));
                m.normals.push_back(Vec3(p.nr * c, p.nr * s, p.nz));
                m.uvs.push_back(Vec2(float(i) / segments, v));
            }
        }
        for (size_t k = 0; k + 1 < piece.size(); ++k) {
            const bool lowOnAxis = piece[k].r <= 0, highOnAxis = piece[k + 1].r <= 0;
            if (lowOnAxis && highOnAxis) continue;
            for (int i = 0; i < segments; ++i) {
                const int a = base + int(k) * row + i, b = a + 1, c = a + row + 1, d = a + row;
                // Faces touching the axis are triangles (their ring there is one point).
                if (lowOnAxis)
                    m.faceVertexIndices.insert(m.faceVertexIndices.end(), {a, c, d});
                else if (highOnAxis)
                    m.faceVertexIndices.insert(m.faceVertexIndices.end(), {a, b, d});
                else
                    m.faceVertexIndices.insert(m.faceVertexIndices.end(), {a, b, c, d});
                m.faceVertexCounts.push_back(lowOnAxis || highOnAxis ? 3 : 4);
            }
        }
    }
    return m;
}

} // namespace dermis
