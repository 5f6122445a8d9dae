#include "scene.h"
#include "trimesh.h"

#include "core/log.h"

#include <opensubdiv/bfr/refinerSurfaceFactory.h>
#include <opensubdiv/bfr/surface.h>
#include <opensubdiv/bfr/surfaceFactoryCache.h>
#include <opensubdiv/bfr/tessellation.h>
#include <opensubdiv/far/error.h>
#include <opensubdiv/far/primvarRefiner.h>
#include <opensubdiv/far/topologyDescriptor.h>
#include <opensubdiv/far/topologyRefinerFactory.h>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <map>
#include <shared_mutex>
#include <unordered_map>

namespace dermis {

namespace Far = OpenSubdiv::Far;
namespace Sdc = OpenSubdiv::Sdc;
namespace Bfr = OpenSubdiv::Bfr;

std::vector<Vec3> weldPositions(const std::vector<Vec3>& positions, std::vector<int>* remap) {
    struct Key {
        uint32_t x, y, z;
        bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
    };
    struct KeyHash {
        size_t operator()(const Key& k) const {
            return (size_t(k.x) * 73856093u) ^ (size_t(k.y) * 19349663u) ^
                   (size_t(k.z) * 83492791u);
        }
    };
    std::unordered_map<Key, int, KeyHash> first;
    remap->resize(positions.size());
    std::vector<Vec3> welded;
    for (size_t i = 0; i < positions.size(); ++i) {
        const Vec3& v = positions[i];
        const Key k{floatToBits(v.x + 0.0f), floatToBits(v.y + 0.0f), floatToBits(v.z + 0.0f)};
        auto [it, inserted] = first.emplace(k, int(welded.size()));
        if (inserted) welded.push_back(v);
        (*remap)[i] = it->second;
    }
    return welded;
}

namespace {

template <int N> struct OsdPrimvar {
    float v[N];
    void Clear(void* = nullptr) {
        for (float& x : v)
            x = 0;
    }
    void AddWithWeight(const OsdPrimvar& s, float w) {
        for (int i = 0; i < N; ++i)
            v[i] += w * s.v[i];
    }
};

// The cleaned-up polygon soup that refinement and triangulation work from.
struct Polygons {
    std::vector<Vec3> positions;
    std::vector<int> counts, indices;
    std::vector<int> sourceFace;
    std::vector<Vec2> uvs;                // face-varying (per corner) or empty
    std::vector<Vec3> normals;            // face-varying or empty
    std::vector<Vec4> tangents;           // face-varying or empty
    std::vector<PrimvarChannel> primvars; // face-varying (per corner)
    std::vector<int> creaseIndices, cornerIndices;
    std::vector<float> creaseSharpness, cornerSharpness;
    std::vector<int> holes;
};

template <class T>
std::vector<T> toCorners(const std::vector<T>& attr, bool faceVaryingHint, size_t numVerts,
                         const std::vector<int>& srcIdx, const std::vector<int>& keptCorners) {
    // attr is per vertex or face-varying over the *input* corners; output per kept corner.
    std::vector<T> out;
    if (attr.empty()) return out;
    if (attr.size() == 1) return std::vector<T>(keptCorners.size(), attr[0]);
    const bool faceVarying =
        attr.size() == srcIdx.size() && (faceVaryingHint || attr.size() != numVerts);
    const bool perVertex = !faceVarying && attr.size() == numVerts;
    if (!perVertex && !faceVarying) return out;
    out.reserve(keptCorners.size());
    for (int c : keptCorners)
        out.push_back(faceVarying ? attr[c] : attr[srcIdx[c]]);
    return out;
}

// The mesh's primvars per kept corner. One whose size fits neither the vertices nor the corners,
// or whose slot repeats an earlier one's, is left out; non-finite values become 0: each warned.
void validatePrimvars(const MeshDesc& d, const std::string& name,
                      const std::vector<int>& keptCorners, Polygons& p) {
    for (const MeshPrimvar& pv : d.primvars) {
        const std::string what = "mesh '" + name + "': primvar slot " + std::to_string(pv.slot);
        if (pv.values.empty()) continue;
        if (std::any_of(p.primvars.begin(), p.primvars.end(),
                        [&](const PrimvarChannel& c) { return c.slot == pv.slot; })) {
            logOnce(LogLevel::Warning, "pvslot:" + what,
                    what + " is given twice; the first is used");
            continue;
        }
        PrimvarChannel ch;
        ch.slot = pv.slot;
        ch.corners = toCorners(pv.values, pv.faceVarying, d.positions.size(), d.faceVertexIndices,
                               keptCorners);
        if (ch.corners.empty() && !keptCorners.empty()) {
            logOnce(LogLevel::Warning, "pvsize:" + what,
                    what + ": its size matches neither vertices nor corners; ignored");
            continue;
        }
        bool finite = true;
        for (Vec4& v : ch.corners)
            if (!isFinite(v)) {
                v = Vec4(0);
                finite = false;
            }
        if (!finite)
            logOnce(LogLevel::Warning, "pvnan:" + what, what + ": NaN/Inf values read as 0");
        p.primvars.push_back(std::move(ch));
    }
}

Polygons validate(const MeshDesc& d) {
    Polygons p;
    const std::string name = d.name.empty() ? std::string("<unnamed mesh>") : d.name;
    const size_t nv = d.positions.size();
    std::vector<bool> finite(nv);
    for (size_t i = 0; i < nv; ++i)
        finite[i] = isFinite(d.positions[i]);
    std::vector<int> keptCorners;
    int dropped = 0;
    size_t offset = 0;
    std::vector<bool> holeSet;
    p.counts.reserve(d.faceVertexCounts.size());
    p.sourceFace.reserve(d.faceVertexCounts.size());
    p.indices.reserve(d.faceVertexIndices.size());
    keptCorners.reserve(d.faceVertexIndices.size());
    if (!d.holeFaces.empty()) {
        holeSet.assign(d.faceVertexCounts.size(), false);
        for (int h : d.holeFaces)
            if (h >= 0 && size_t(h) < holeSet.size()) holeSet[h] = true;
    }
    for (size_t f = 0; f < d.faceVertexCounts.size(); ++f) {
        const int n = d.faceVertexCounts[f];
        if (n < 0 || offset + size_t(n) > d.faceVertexIndices.size()) {
            logWarning("mesh '" + name + "': face vertex counts exceed the index array at face " +
                       std::to_string(f) + "; remaining faces dropped");
            break;
        }
        bool ok = n >= 3;
        for (int k = 0; k < n && ok; ++k) {
            const int vi = d.faceVertexIndices[offset + k];
            ok = vi >= 0 && size_t(vi) < nv && finite[vi];
        }
        if (ok) {
            if (!holeSet.empty() && holeSet[f]) p.holes.push_back(int(p.counts.size()));
            p.counts.push_back(n);
            p.sourceFace.push_back(int(f));
            for (int k = 0; k < n; ++k) {
                p.indices.push_back(d.faceVertexIndices[offset + k]);
                keptCorners.push_back(int(offset + k));
            }
        } else {
            ++dropped;
        }
        offset += size_t(std::max(n, 0));
    }
    if (dropped)
        logWarning(
            "mesh '" + name + "': dropped " + std::to_string(dropped) +
            " face(s) with fewer than 3 vertices, out-of-range indices or NaN/Inf positions");
    p.positions = d.positions;
    for (size_t i = 0; i < nv; ++i)
        if (!finite[i]) p.positions[i] = Vec3(0); // referenced by no kept face
    p.uvs = toCorners(d.uvs, d.uvsFaceVarying, nv, d.faceVertexIndices, keptCorners);
    p.normals = toCorners(d.normals, d.normalsFaceVarying, nv, d.faceVertexIndices, keptCorners);
    p.tangents = toCorners(d.tangents, d.tangentsFaceVarying, nv, d.faceVertexIndices, keptCorners);
    validatePrimvars(d, name, keptCorners, p);
    for (const Vec2& uv : p.uvs)
        if (!isFinite(uv)) {
            logWarning("mesh '" + name + "': NaN/Inf texture coordinates; UVs ignored");
            p.uvs.clear();
            break;
        }
    for (Vec3& n : p.normals)
        n = safeNormalize(n, Vec3(0));
    if (!d.uvs.empty() && p.uvs.empty())
        logOnce(LogLevel::Warning, "uvsize:" + name,
                "mesh '" + name + "': uv array size matches neither vertices nor corners; ignored");
    for (size_t i = 0; i + 1 < d.creaseIndices.size(); i += 2) {
        const int a = d.creaseIndices[i], b = d.creaseIndices[i + 1];
        if (a < 0 || b < 0 || size_t(a) >= nv || size_t(b) >= nv) continue;
        p.creaseIndices.push_back(a);
        p.creaseIndices.push_back(b);
        p.creaseSharpness.push_back(i / 2 < d.creaseSharpness.size() ? d.creaseSharpness[i / 2]
                                                                     : 10.f);
    }
    for (size_t i = 0; i < d.cornerIndices.size(); ++i) {
        const int a = d.cornerIndices[i];
        if (a < 0 || size_t(a) >= nv) continue;
        p.cornerIndices.push_back(a);
        p.cornerSharpness.push_back(i < d.cornerSharpness.size() ? d.cornerSharpness[i] : 10.f);
    }
    return p;
}

// Merges vertices with bit-identical positions (glTF splits them at UV seams),
// so that subdivision does not tear the surface along seams.
void weldByPosition(Polygons& p) {
    std::vector<int> remap;
    std::vector<Vec3> welded = weldPositions(p.positions, &remap);
    if (welded.size() == p.positions.size()) return;
    for (int& i : p.indices)
        i = remap[i];
    for (int& i : p.creaseIndices)
        i = remap[i];
    for (int& i : p.cornerIndices)
        i = remap[i];
    p.positions = std::move(welded);
}

// The polygons fanned into triangles, every corner attribute with them; the positions are moved
// out of `p`. Each face's first triangle is known beforehand, so faces are written in parallel
// (an implicit shape's fine tessellation is tens of thousands of them).
void triangulate(Polygons& p, TriMesh& out) {
    const size_t nf = p.counts.size();
    std::vector<bool> hole(nf, false);
    for (int h : p.holes)
        hole[size_t(h)] = true;
    std::vector<size_t> firstCorner(nf), firstTriangle(nf);
    size_t corners = 0, triangles = 0;
    for (size_t f = 0; f < nf; ++f) {
        firstCorner[f] = corners;
        firstTriangle[f] = triangles;
        corners += size_t(p.counts[f]);
        if (!hole[f]) triangles += size_t(p.counts[f] - 2); // validate keeps n >= 3
    }
    out.positions = std::move(p.positions);
    out.indices.resize(3 * triangles);
    out.sourceFace.resize(triangles);
    if (!p.uvs.empty()) out.uvs.resize(3 * triangles);
    if (!p.normals.empty()) out.normals.resize(3 * triangles);
    if (!p.tangents.empty()) out.tangents.resize(3 * triangles);
    out.primvars.resize(p.primvars.size());
    for (size_t j = 0; j < p.primvars.size(); ++j) {
        out.primvars[j].slot = p.primvars[j].slot;
        out.primvars[j].corners.resize(3 * triangles);
    }
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, nf, 2048), [&](const tbb::blocked_range<size_t>& r) {
            for (size_t f = r.begin(); f < r.end(); ++f) {
                if (hole[f]) continue;
                const size_t corner = firstCorner[f];
                size_t t = firstTriangle[f];
                for (int k = 1; k + 1 < p.counts[f]; ++k, ++t) {
                    const size_t c[3] = {corner, corner + size_t(k), corner + size_t(k) + 1};
                    for (int v = 0; v < 3; ++v) {
                        const size_t to = 3 * t + size_t(v), from = c[v];
                        out.indices[to] = uint32_t(p.indices[from]);
                        if (!p.uvs.empty()) out.uvs[to] = p.uvs[from];
                        if (!p.normals.empty()) out.normals[to] = p.normals[from];
                        if (!p.tangents.empty()) out.tangents[to] = p.tangents[from];
                        for (size_t j = 0; j < p.primvars.size(); ++j)
                            out.primvars[j].corners[to] = p.primvars[j].corners[from];
                    }
                    out.sourceFace[t] = uint32_t(p.sourceFace[f]);
                }
            }
        });
}

// Face normals averaged per vertex by angle, for meshes that carry none and
// as a fallback where limit tangents degenerate.
void fillMissingNormals(TriMesh& m) {
    const size_t nt = m.triangleCount();
    const bool have = m.normals.size() == nt * 3;
    // A refined mesh has its limit normals everywhere but at degenerate points: nothing to
    // average then (the angle weights cost an acos per corner).
    if (have && std::all_of(m.normals.begin(), m.normals.end(),
                            [](const Vec3& n) { return glm::dot(n, n) >= 0.5f; }))
        return;
    std::vector<Vec3> acc(m.positions.size(), Vec3(0));
    std::vector<Vec3> faceN(nt);
    for (size_t t = 0; t < nt; ++t) {
        const Vec3& a = m.positions[m.indices[3 * t]];
        const Vec3& b = m.positions[m.indices[3 * t + 1]];
        const Vec3& c = m.positions[m.indices[3 * t + 2]];
        const Vec3 cr = glm::cross(b - a, c - a);
        faceN[t] = safeNormalize(cr, Vec3(0, 0, 1));
        for (int k = 0; k < 3; ++k) {
            const Vec3& p0 = m.positions[m.indices[3 * t + k]];
            const Vec3& p1 = m.positions[m.indices[3 * t + (k + 1) % 3]];
            const Vec3& p2 = m.positions[m.indices[3 * t + (k + 2) % 3]];
            const float angle = safeAcos(
                glm::dot(safeNormalize(p1 - p0, Vec3(0)), safeNormalize(p2 - p0, Vec3(0))));
            if (glm::dot(cr, cr) > 0) acc[m.indices[3 * t + k]] += faceN[t] * angle;
        }
    }
    if (!have) m.normals.assign(nt * 3, Vec3(0));
    for (size_t t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
            Vec3& n = m.normals[3 * t + k];
            if (glm::dot(n, n) < 0.5f) n = safeNormalize(acc[m.indices[3 * t + k]], faceN[t]);
        }
}

// The base level OpenSubdiv refines from: the topology, its scheme and options, and the uvs and
// primvars as indexed face-varying channels (identical values share an index): the uvs are
// channel 0 when there are any, the primvars follow in order.
struct Topology {
    std::unique_ptr<Far::TopologyRefiner> refiner;
    std::vector<OsdPrimvar<2>> uvValues;
    std::vector<std::vector<OsdPrimvar<4>>> primvarValues;
    int primvarChannel(size_t k) const { return int(k) + (uvValues.empty() ? 0 : 1); }
};

// Per-corner values as an indexed face-varying channel: bit-identical values (-0 as +0) share
// an index.
template <int N, class T>
void indexFaceVarying(const std::vector<T>& corners, std::vector<int>* index,
                      std::vector<OsdPrimvar<N>>* values) {
    using Key = std::array<uint32_t, N>;
    struct KeyHash {
        size_t operator()(const Key& k) const {
            size_t h = 0;
            for (uint32_t x : k)
                h = h * 0x9E3779B1u ^ x;
            return h;
        }
    };
    std::unordered_map<Key, int, KeyHash> seen;
    index->reserve(corners.size());
    for (const T& c : corners) {
        Key key;
        OsdPrimvar<N> value;
        for (int i = 0; i < N; ++i) {
            value.v[i] = c[i] + 0.0f;
            key[size_t(i)] = floatToBits(value.v[i]);
        }
        auto [it, inserted] = seen.emplace(key, int(values->size()));
        if (inserted) values->push_back(value);
        index->push_back(it->second);
    }
}

Topology createTopology(const MeshDesc& d, const Polygons& p, const std::string& name) {
    Sdc::SchemeType scheme = Sdc::SCHEME_CATMARK;
    if (d.scheme == SubdivScheme::Loop) {
        bool allTris = true;
        for (int c : p.counts)
            allTris = allTris && c == 3;
        if (allTris)
            scheme = Sdc::SCHEME_LOOP;
        else
            logWarning("mesh '" + name + "': Loop needs triangles only; using Catmull-Clark");
    } else if (d.scheme == SubdivScheme::Bilinear) {
        scheme = Sdc::SCHEME_BILINEAR;
    }
    Sdc::Options opts;
    opts.SetVtxBoundaryInterpolation(d.boundary == BoundaryInterpolation::None
                                         ? Sdc::Options::VTX_BOUNDARY_NONE
                                     : d.boundary == BoundaryInterpolation::EdgeOnly
                                         ? Sdc::Options::VTX_BOUNDARY_EDGE_ONLY
                                         : Sdc::Options::VTX_BOUNDARY_EDGE_AND_CORNER);
    static const Sdc::Options::FVarLinearInterpolation fvarMap[] = {
        Sdc::Options::FVAR_LINEAR_NONE,          Sdc::Options::FVAR_LINEAR_CORNERS_ONLY,
        Sdc::Options::FVAR_LINEAR_CORNERS_PLUS1, Sdc::Options::FVAR_LINEAR_CORNERS_PLUS2,
        Sdc::Options::FVAR_LINEAR_BOUNDARIES,    Sdc::Options::FVAR_LINEAR_ALL};
    opts.SetFVarLinearInterpolation(fvarMap[int(d.fvarInterpolation)]);

    Far::TopologyDescriptor desc;
    desc.numVertices = int(p.positions.size());
    desc.numFaces = int(p.counts.size());
    desc.numVertsPerFace = p.counts.data();
    desc.vertIndicesPerFace = p.indices.data();
    desc.numCreases = int(p.creaseSharpness.size());
    desc.creaseVertexIndexPairs = p.creaseIndices.data();
    desc.creaseWeights = p.creaseSharpness.data();
    desc.numCorners = int(p.cornerSharpness.size());
    desc.cornerVertexIndices = p.cornerIndices.data();
    desc.cornerWeights = p.cornerSharpness.data();
    desc.numHoles = int(p.holes.size());
    desc.holeIndices = p.holes.data();

    Topology topology;
    std::vector<std::vector<int>> indices(p.primvars.size() + 1);
    std::vector<Far::TopologyDescriptor::FVarChannel> channels;
    auto addChannel = [&](size_t values, const std::vector<int>& valueIndices) {
        channels.emplace_back();
        channels.back().numValues = int(values);
        channels.back().valueIndices = valueIndices.data();
    };
    if (!p.uvs.empty()) {
        indexFaceVarying(p.uvs, &indices.back(), &topology.uvValues);
        addChannel(topology.uvValues.size(), indices.back());
    }
    topology.primvarValues.resize(p.primvars.size());
    for (size_t k = 0; k < p.primvars.size(); ++k) {
        indexFaceVarying(p.primvars[k].corners, &indices[k], &topology.primvarValues[k]);
        addChannel(topology.primvarValues[k].size(), indices[k]);
    }
    desc.numFVarChannels = int(channels.size());
    desc.fvarChannels = channels.data();

    // OpenSubdiv prints its warnings and errors to stdout, which may be a host's data stream
    // (usdcat, a farm's log parser): they go through the log instead, once each. Installed on
    // first use (its setters are not thread-safe; a static's initialisation is).
    static const bool quiet = [] {
        Far::SetWarningCallback([](const char* msg) {
            logOnce(LogLevel::Warning, std::string("osd:") + msg,
                    std::string("OpenSubdiv: ") + msg);
        });
        Far::SetErrorCallback([](Far::ErrorType, const char* msg) {
            logOnce(LogLevel::Warning, std::string("osd:") + msg,
                    std::string("OpenSubdiv: ") + msg);
        });
        return true;
    }();
    (void)quiet;
    using Factory = Far::TopologyRefinerFactory<Far::TopologyDescriptor>;
    topology.refiner.reset(Factory::Create(desc, Factory::Options(scheme, opts)));
    if (!topology.refiner)
        logWarning("mesh '" + name + "': OpenSubdiv rejected the topology; rendered unrefined");
    return topology;
}

// A face-varying channel refined to `level` and taken to its limit (only refined where the mesh
// is not manifold: OpenSubdiv's limit masks need a manifold neighbourhood).
template <int N>
std::vector<OsdPrimvar<N>> limitFaceVarying(const Far::TopologyRefiner& refiner,
                                            const Far::PrimvarRefiner& pr, int level, int channel,
                                            const std::vector<OsdPrimvar<N>>& base, bool manifold) {
    std::vector<OsdPrimvar<N>> fv(size_t(refiner.GetNumFVarValuesTotal(channel)));
    std::copy(base.begin(), base.end(), fv.begin());
    OsdPrimvar<N>* src = fv.data();
    for (int l = 1; l <= level; ++l) {
        OsdPrimvar<N>* dst = src + refiner.GetLevel(l - 1).GetNumFVarValues(channel);
        pr.InterpolateFaceVarying(l, src, dst, channel);
        src = dst;
    }
    std::vector<OsdPrimvar<N>> limit(size_t(refiner.GetLevel(level).GetNumFVarValues(channel)));
    if (manifold)
        pr.LimitFaceVarying(src, limit, channel);
    else
        std::copy(src, src + limit.size(), limit.begin());
    return limit;
}

// Uniform refinement to `level` (Far), limit positions and normals at the last level's vertices:
// for meshes the per-face evaluation does not take (creases or corners, non-manifold ones).
bool refineUniform(Topology& topology, const Polygons& p, int level, const std::string& name,
                   TriMesh& out) {
    std::unique_ptr<Far::TopologyRefiner>& refiner = topology.refiner;
    Far::TopologyRefiner::UniformOptions uo(level);
    uo.fullTopologyInLastLevel = true;
    refiner->RefineUniform(uo);

    std::vector<OsdPrimvar<3>> verts(refiner->GetNumVerticesTotal());
    for (size_t i = 0; i < p.positions.size(); ++i)
        verts[i] = {{p.positions[i].x, p.positions[i].y, p.positions[i].z}};
    Far::PrimvarRefiner pr(*refiner);
    OsdPrimvar<3>* src = verts.data();
    for (int l = 1; l <= level; ++l) {
        OsdPrimvar<3>* dst = src + refiner->GetLevel(l - 1).GetNumVertices();
        pr.Interpolate(l, src, dst);
        src = dst;
    }
    const Far::TopologyLevel& last = refiner->GetLevel(level);
    const int nLast = last.GetNumVertices();
    // OpenSubdiv's limit masks assume a manifold neighbourhood: at a non-manifold vertex (an
    // edge with three faces or more, a face that repeats a vertex) the crease tangent mask is
    // written past its weight buffer (a heap overflow found by fuzz_translate). Such a mesh
    // keeps its refined points and uvs, with normals from the faces (fillMissingNormals).
    bool manifold = true;
    for (int v = 0; v < nLast && manifold; ++v)
        manifold = !last.IsVertexNonManifold(v);
    if (!manifold)
        logWarning("mesh '" + name + "': non-manifold topology; refined without the limit surface");
    std::vector<OsdPrimvar<3>> limitP(nLast), du(nLast), dv(nLast); // zero: no limit normal
    if (manifold)
        pr.Limit(src, limitP, du, dv);
    else
        std::copy(src, src + nLast, limitP.begin());
    std::vector<OsdPrimvar<2>> limitUv;
    if (!topology.uvValues.empty())
        limitUv = limitFaceVarying(*refiner, pr, level, 0, topology.uvValues, manifold);
    std::vector<std::vector<OsdPrimvar<4>>> limitPrimvars;
    for (size_t k = 0; k < topology.primvarValues.size(); ++k)
        limitPrimvars.push_back(limitFaceVarying(*refiner, pr, level, topology.primvarChannel(k),
                                                 topology.primvarValues[k], manifold));

    out.positions.resize(nLast);
    std::vector<Vec3> vn(nLast);
    for (int i = 0; i < nLast; ++i) {
        out.positions[i] = Vec3(limitP[i].v[0], limitP[i].v[1], limitP[i].v[2]);
        const Vec3 t1(du[i].v[0], du[i].v[1], du[i].v[2]), t2(dv[i].v[0], dv[i].v[1], dv[i].v[2]);
        vn[i] = safeNormalize(glm::cross(t1, t2), Vec3(0));
        if (!isFinite(out.positions[i]))
            out.positions[i] = Vec3(src[i].v[0], src[i].v[1], src[i].v[2]);
    }
    // Free the refinement levels' points before the per-corner arrays exist (the peak).
    std::vector<OsdPrimvar<3>>().swap(verts);
    std::vector<OsdPrimvar<3>>().swap(limitP);
    std::vector<OsdPrimvar<3>>().swap(du);
    std::vector<OsdPrimvar<3>>().swap(dv);
    // The triangles (each refined face fanned), their uv corners and base faces (for the
    // elementId AOV), read before the refiner goes: its topology is the largest part.
    size_t triangles = 0;
    for (int f = 0; f < last.GetNumFaces(); ++f)
        if (!last.IsFaceHole(f))
            triangles += size_t(std::max(0, last.GetFaceVertices(f).size() - 2));
    out.indices.reserve(3 * triangles);
    out.sourceFace.reserve(triangles);
    std::vector<uint32_t> uvCorner;
    if (!limitUv.empty()) uvCorner.reserve(3 * triangles);
    std::vector<Far::ConstIndexArray> facePrimvars; // a face's values in each primvar channel
    out.primvars.resize(limitPrimvars.size());
    for (size_t k = 0; k < limitPrimvars.size(); ++k) {
        out.primvars[k].slot = p.primvars[k].slot;
        out.primvars[k].corners.reserve(3 * triangles);
    }
    for (int f = 0; f < last.GetNumFaces(); ++f) {
        if (last.IsFaceHole(f)) continue;
        int base = f;
        for (int l = level; l > 0; --l)
            base = refiner->GetLevel(l).GetFaceParentFace(base);
        const auto fvIdx = last.GetFaceVertices(f);
        Far::ConstIndexArray fuv;
        if (!limitUv.empty()) fuv = last.GetFaceFVarValues(f, 0);
        facePrimvars.clear();
        for (size_t j = 0; j < limitPrimvars.size(); ++j)
            facePrimvars.push_back(last.GetFaceFVarValues(f, topology.primvarChannel(j)));
        for (int k = 1; k + 1 < fvIdx.size(); ++k) {
            for (int ci : {0, k, k + 1}) {
                out.indices.push_back(uint32_t(fvIdx[ci]));
                if (!limitUv.empty()) uvCorner.push_back(uint32_t(fuv[ci]));
                for (size_t j = 0; j < limitPrimvars.size(); ++j) {
                    const OsdPrimvar<4>& x = limitPrimvars[j][size_t(facePrimvars[j][ci])];
                    out.primvars[j].corners.emplace_back(x.v[0], x.v[1], x.v[2], x.v[3]);
                }
            }
            out.sourceFace.push_back(uint32_t(p.sourceFace[base]));
        }
    }
    refiner.reset();
    out.normals.resize(out.indices.size());
    for (size_t c = 0; c < out.indices.size(); ++c)
        out.normals[c] = vn[out.indices[c]];
    out.uvs.resize(uvCorner.size());
    for (size_t c = 0; c < uvCorner.size(); ++c)
        out.uvs[c] = Vec2(limitUv[uvCorner[c]].v[0], limitUv[uvCorner[c]].v[1]);
    return true;
}

// One primvar of a face's surface (positions, uvs) and its derivatives at a pattern's points.
struct SurfaceSamples {
    explicit SurfaceSamples(int size) : point(size) {}
    Bfr::Surface<float>::PointDescriptor point;
    std::vector<float> patchPoints, value, du, dv;
    // Without `derivatives`, only the values (du and dv stay empty).
    void evaluate(const Bfr::Surface<float>& surface, const float* meshValues,
                  const std::vector<float>& coords, bool derivatives = true) {
        const size_t n = coords.size() / 2, size = size_t(point.size);
        value.resize(size * n);
        du.resize(derivatives ? size * n : 0);
        dv.resize(derivatives ? size * n : 0);
        patchPoints.resize(size * size_t(surface.GetNumPatchPoints()));
        surface.PreparePatchPoints(meshValues, point, patchPoints.data(), point);
        for (size_t c = 0; c < n; ++c)
            if (derivatives)
                surface.Evaluate(&coords[2 * c], patchPoints.data(), point, &value[size * c],
                                 &du[size * c], &dv[size * c]);
            else
                surface.Evaluate(&coords[2 * c], patchPoints.data(), point, &value[size * c]);
    }
    static Vec3 vec3(const std::vector<float>& a, size_t c) {
        return Vec3(a[3 * c], a[3 * c + 1], a[3 * c + 2]);
    }
    static Vec2 vec2(const std::vector<float>& a, size_t c) { return Vec2(a[2 * c], a[2 * c + 1]); }
    static Vec4 vec4(const std::vector<float>& a, size_t c) {
        return Vec4(a[4 * c], a[4 * c + 1], a[4 * c + 2], a[4 * c + 3]);
    }
};

// The tangent along the texture's u of a surface with derivatives dpdu, dpdv over its own
// parameters, whose uvs have derivatives duvdu, duvdv there: dp/ds, made orthogonal to the unit
// normal n, with the handedness of (n, dp/ds, dp/dt) in w. Zero where the uvs are degenerate
// or n is (fixTangents gives those a frame once the normals are final).
Vec4 uvTangent(Vec3 dpdu, Vec3 dpdv, Vec2 duvdu, Vec2 duvdv, Vec3 n) {
    const float det = duvdu.x * duvdv.y - duvdv.x * duvdu.y;
    if (!(std::abs(det) > 1e-20f) || glm::dot(n, n) < 0.5f) return Vec4(0);
    const Vec3 dpds = (dpdu * duvdv.y - dpdv * duvdu.y) / det;
    const Vec3 dpdt = (dpdv * duvdu.x - dpdu * duvdv.x) / det;
    const Vec3 t = safeNormalize(dpds - n * glm::dot(n, dpds), Vec3(0));
    if (!isFinite(dpdt) || glm::dot(t, t) < 0.5f) return Vec4(0);
    return Vec4(t, glm::dot(glm::cross(n, t), dpdt) < 0 ? -1.0f : 1.0f);
}

// Corners whose tangent is missing (zero) get one orthogonal to their normal.
void fixTangents(TriMesh& m) {
    for (size_t c = 0; c < m.tangents.size(); ++c)
        if (glm::dot(Vec3(m.tangents[c]), Vec3(m.tangents[c])) < 0.5f)
            m.tangents[c] = Vec4(Frame(m.normals[c]).t, 1);
}

// The limit surface tessellated face by face (OpenSubdiv's Bfr), in parallel over the faces:
// no refined levels are held, only the base topology and the output. Each base face gets a
// uniform pattern of 2^level segments per edge, which places the points where uniform
// refinement's level would (dyadic parameters). Points on a base vertex or edge are shared with
// the neighbouring faces: each is evaluated by one owner face (the first that has a limit
// surface), so that no two faces write one point and the surface never cracks. Normals, uvs
// and the triangles' source faces are per corner and come from each face's own evaluation, as
// are the tangents where there are uvs: the surface's derivative along the texture's u, from the
// derivatives of the positions and of the uvs over the face.
// False (nothing written) where it does not apply: creases or corners, non-manifold topology,
// or a surface that does not evaluate to finite points; the caller then refines uniformly.
bool tessellateLimitSurface(const Topology& topology, const Polygons& p, int level, TriMesh& out) {
    // Creases and corners stay with uniform refinement: Bfr 3.5's irregular patch builder reads
    // past its edges on some creased neighbourhoods (fuzz_translate found one, kept in
    // fuzz/regressions/translate/bfr-crease-irregular-patch).
    if (!p.creaseSharpness.empty() || !p.cornerSharpness.empty()) return false;
    const Far::TopologyRefiner& refiner = *topology.refiner;
    const Far::TopologyLevel& base = refiner.GetLevel(0);
    for (int v = 0; v < base.GetNumVertices(); ++v)
        if (base.IsVertexNonManifold(v)) return false;
    for (int e = 0; e < base.GetNumEdges(); ++e)
        if (base.IsEdgeNonManifold(e)) return false;

    using Cache =
        Bfr::SurfaceFactoryCacheThreaded<std::shared_mutex, std::shared_lock<std::shared_mutex>,
                                         std::unique_lock<std::shared_mutex>>;
    // Around extraordinary vertices Bfr approximates the limit by patches of a refinement to
    // some level: to the level asked for, the points are those of uniform refinement.
    Bfr::SurfaceFactory::Options factoryOptions;
    factoryOptions.SetDefaultFVarID(0).SetApproxLevelSmooth(level).SetApproxLevelSharp(
        std::max(level, 6));
    Bfr::RefinerSurfaceFactory<Cache> factory(refiner, factoryOptions);
    const bool withUv = !topology.uvValues.empty();
    const size_t primvarCount = topology.primvarValues.size();
    std::vector<Bfr::SurfaceFactory::FVarID> fvarIds(primvarCount + (withUv ? 1 : 0));
    for (size_t k = 0; k < fvarIds.size(); ++k)
        fvarIds[k] = Bfr::SurfaceFactory::FVarID(k);
    const int rate = 1 << level;

    // One tessellation pattern per face size (the scheme fixes the parameterization).
    struct Pattern {
        std::vector<float> coords; // (u, v) per point: the boundary's first, then the interior's
        std::vector<int> facets;   // 4 per facet; the 4th is -1 for a triangle
        int boundary = 0, interior = 0;
        size_t triangles = 0;
    };
    std::map<int, Pattern> patterns;
    const bool quads = refiner.GetSchemeType() != Sdc::SCHEME_LOOP;
    auto patternFor = [&](Far::Index f) -> const Pattern* {
        const int size = base.GetFaceVertices(f).size();
        auto found = patterns.find(size);
        if (found != patterns.end()) return &found->second;
        Bfr::Tessellation::Options options;
        options.SetFacetSize(4).PreserveQuads(quads);
        const Bfr::Tessellation tess(factory.GetFaceParameterization(f), rate, options);
        if (!tess.IsValid() || tess.GetNumBoundaryCoords() != size * rate) return nullptr;
        Pattern pattern;
        pattern.boundary = tess.GetNumBoundaryCoords();
        pattern.interior = tess.GetNumInteriorCoords();
        pattern.coords.resize(2 * size_t(tess.GetNumCoords()));
        tess.GetCoords(pattern.coords.data());
        // The sharing below relies on the boundary running from corner i along edge i.
        float corner[2];
        for (int i = 0; i < size; ++i) {
            tess.GetVertexCoord(i, corner);
            if (corner[0] != pattern.coords[2 * i * rate] ||
                corner[1] != pattern.coords[2 * i * rate + 1])
                return nullptr;
        }
        pattern.facets.resize(4 * size_t(tess.GetNumFacets()));
        tess.GetFacets(pattern.facets.data());
        for (size_t k = 3; k < pattern.facets.size(); k += 4)
            pattern.triangles += pattern.facets[k] < 0 ? 1 : 2;
        return &patterns.emplace(size, std::move(pattern)).first->second;
    };

    // Serially: which face owns each shared point, where every point and triangle goes.
    constexpr uint32_t kNone = ~0u;
    const int nf = base.GetNumFaces();
    std::vector<const Pattern*> facePattern(nf, nullptr);
    std::vector<int> vertexOwner(base.GetNumVertices(), -1), edgeOwner(base.GetNumEdges(), -1);
    std::vector<uint32_t> vertexPoint(base.GetNumVertices(), kNone);
    std::vector<uint32_t> edgePoints(base.GetNumEdges(), kNone), interiorPoints(nf, 0);
    std::vector<size_t> firstTriangle(nf, 0);
    size_t points = 0, triangles = 0;
    for (Far::Index f = 0; f < nf; ++f) {
        firstTriangle[f] = triangles;
        if (!factory.FaceHasLimitSurface(f)) continue; // a hole, or no limit (boundary "none")
        const Pattern* pattern = patternFor(f);
        if (!pattern) return false;
        facePattern[f] = pattern;
        const auto verts = base.GetFaceVertices(f);
        const auto edges = base.GetFaceEdges(f);
        for (int i = 0; i < verts.size(); ++i) {
            if (vertexOwner[verts[i]] < 0) {
                vertexOwner[verts[i]] = f;
                vertexPoint[verts[i]] = uint32_t(points++);
            }
            if (edgeOwner[edges[i]] < 0) {
                edgeOwner[edges[i]] = f;
                edgePoints[edges[i]] = uint32_t(points);
                points += size_t(rate - 1);
            }
        }
        interiorPoints[f] = uint32_t(points);
        points += size_t(pattern->interior);
        triangles += pattern->triangles;
    }
    if (points >= kNone || 3 * triangles >= kNone) return false;

    TriMesh mesh;
    mesh.positions.resize(points);
    mesh.indices.resize(3 * triangles);
    mesh.normals.resize(3 * triangles);
    if (withUv) {
        mesh.uvs.resize(3 * triangles);
        mesh.tangents.resize(3 * triangles);
    }
    mesh.sourceFace.resize(triangles);
    mesh.primvars.resize(primvarCount);
    for (size_t k = 0; k < primvarCount; ++k) {
        mesh.primvars[k].slot = p.primvars[k].slot;
        mesh.primvars[k].corners.resize(3 * triangles);
    }
    const float* meshPoints = &p.positions[0].x;
    const float* meshUvs = withUv ? topology.uvValues[0].v : nullptr;
    std::atomic<bool> finite{true}, evaluated{true};
    const auto tessellateFaces = [&](const tbb::blocked_range<Far::Index>& range) {
        // The uvs' surface first, then the primvars'; one set of samples each.
        Bfr::Surface<float> surface;
        std::vector<Bfr::Surface<float>> fvarSurfaces(fvarIds.size());
        SurfaceSamples xyz(3), uv(2);
        std::vector<SurfaceSamples> primvars(primvarCount, SurfaceSamples(4));
        std::vector<uint32_t> pointIndex;
        std::vector<Vec3> pointNormal;
        std::vector<Vec4> pointTangent;
        for (Far::Index f = range.begin(); f != range.end(); ++f) {
            const Pattern* pattern = facePattern[f];
            if (!pattern) continue;
            // Every surface from one gathering of the face's neighbourhood.
            if (!factory.InitSurfaces(f, &surface, fvarSurfaces.data(), fvarIds.data(),
                                      int(fvarIds.size()))) {
                evaluated = false;
                return;
            }
            const size_t n = pattern->coords.size() / 2;
            xyz.evaluate(surface, meshPoints, pattern->coords);
            if (withUv) uv.evaluate(fvarSurfaces[0], meshUvs, pattern->coords);
            for (size_t k = 0; k < primvarCount; ++k)
                primvars[k].evaluate(fvarSurfaces[size_t(topology.primvarChannel(k))],
                                     topology.primvarValues[k][0].v, pattern->coords, false);
            // The pattern's points in the shared numbering; the owner writes each position.
            const auto verts = base.GetFaceVertices(f);
            const auto edges = base.GetFaceEdges(f);
            pointIndex.resize(n);
            // Each point's normal and tangent once: several corners share a point.
            pointNormal.resize(n);
            if (withUv) pointTangent.resize(n);
            for (size_t c = 0; c < n; ++c) {
                const Vec3 tu = xyz.vec3(xyz.du, c), tv = xyz.vec3(xyz.dv, c);
                pointNormal[c] = safeNormalize(glm::cross(tu, tv), Vec3(0));
                if (withUv)
                    pointTangent[c] =
                        uvTangent(tu, tv, uv.vec2(uv.du, c), uv.vec2(uv.dv, c), pointNormal[c]);
            }
            auto place = [&](size_t c, uint32_t point, bool owned) {
                pointIndex[c] = point;
                if (!owned) return;
                const Vec3 x = xyz.vec3(xyz.value, c);
                if (!isFinite(x)) finite = false;
                mesh.positions[point] = x;
            };
            for (int i = 0; i < verts.size(); ++i) {
                const size_t corner = size_t(i) * size_t(rate);
                place(corner, vertexPoint[verts[i]], vertexOwner[verts[i]] == f);
                const bool forward = base.GetEdgeVertices(edges[i])[0] == verts[i];
                for (int k = 1; k < rate; ++k)
                    place(corner + size_t(k),
                          edgePoints[edges[i]] + uint32_t(forward ? k - 1 : rate - 1 - k),
                          edgeOwner[edges[i]] == f);
            }
            for (int k = 0; k < pattern->interior; ++k)
                place(size_t(pattern->boundary + k), interiorPoints[f] + uint32_t(k), true);
            // Each facet fanned from its first corner, as uniform refinement's faces are.
            size_t t = firstTriangle[f];
            auto triangle = [&](int a, int b, int c) {
                for (int j = 0; j < 3; ++j) {
                    const size_t k = size_t(j == 0 ? a : j == 1 ? b : c), corner = 3 * t + j;
                    mesh.indices[corner] = pointIndex[k];
                    mesh.normals[corner] = pointNormal[k];
                    for (size_t q = 0; q < primvarCount; ++q)
                        mesh.primvars[q].corners[corner] = primvars[q].vec4(primvars[q].value, k);
                    if (!withUv) continue;
                    mesh.uvs[corner] = uv.vec2(uv.value, k);
                    mesh.tangents[corner] = pointTangent[k];
                }
                mesh.sourceFace[t++] = uint32_t(p.sourceFace[f]);
            };
            for (size_t q = 0; q < pattern->facets.size(); q += 4) {
                const int* facet = &pattern->facets[q];
                triangle(facet[0], facet[1], facet[2]);
                if (facet[3] >= 0) triangle(facet[0], facet[2], facet[3]);
            }
        }
    };
    // Isolated: a render pass's tasks must not be picked up by a thread waiting here.
    tbb::this_task_arena::isolate(
        [&] { tbb::parallel_for(tbb::blocked_range<Far::Index>(0, nf, 32), tessellateFaces); });
    if (!evaluated || !finite) return false;
    out = std::move(mesh);
    return true;
}

// Moves every vertex along its normal by the displacement at its uvs (the mean over a vertex's
// corners: one height per position, so welded seams stay closed), then replaces the normals by
// the displaced surface's (angle-weighted face normals, smooth across the whole mesh).
void displaceVertices(TriMesh& m, const DisplacementFn& height, const std::string& name) {
    const size_t nv = m.positions.size(), nc = m.indices.size();
    if (m.uvs.size() != nc) {
        logOnce(LogLevel::Warning, "disp-uv:" + name,
                "mesh '" + name + "': displacement needs texture coordinates; not displaced");
        return;
    }
    // Filter the height over about one refined edge in uv (no finer detail can be held).
    std::vector<float> uvEdges;
    uvEdges.reserve(nc / 3 + 1);
    for (size_t c = 0; c + 2 < nc; c += 3 * 7) // a sample of triangles is enough for a median
        uvEdges.push_back(glm::length(m.uvs[c + 1] - m.uvs[c]));
    std::nth_element(uvEdges.begin(), uvEdges.begin() + uvEdges.size() / 2, uvEdges.end());
    const float footprint = uvEdges.empty() ? 0.0f : uvEdges[uvEdges.size() / 2];
    std::vector<double> sum(nv, 0.0);
    std::vector<Vec3> normal(nv, Vec3(0));
    std::vector<uint32_t> count(nv, 0);
    for (size_t c = 0; c < nc; ++c) {
        const uint32_t v = m.indices[c];
        const float h = height(m.uvs[c], footprint);
        if (std::isfinite(h)) {
            sum[v] += h;
            ++count[v];
        }
        normal[v] += m.normals[c];
    }
    size_t bad = 0;
    for (size_t v = 0; v < nv; ++v) {
        if (!count[v]) continue;
        const Vec3 n = safeNormalize(normal[v], Vec3(0));
        const Vec3 moved = m.positions[v] + n * float(sum[v] / count[v]);
        if (isFinite(moved))
            m.positions[v] = moved;
        else
            ++bad;
    }
    if (bad)
        logWarning("mesh '" + name + "': " + std::to_string(bad) +
                   " vertices kept in place (their displacement was not finite)");
    std::fill(m.normals.begin(), m.normals.end(), Vec3(0));
    fillMissingNormals(m);
}

} // namespace

size_t TriMesh::bytes() const {
    size_t primvarBytes = primvars.capacity() * sizeof(PrimvarChannel);
    for (const PrimvarChannel& ch : primvars)
        primvarBytes += ch.corners.capacity() * sizeof(Vec4);
    return positions.capacity() * sizeof(Vec3) + indices.capacity() * sizeof(uint32_t) +
           normals.capacity() * sizeof(Vec3) + uvs.capacity() * sizeof(Vec2) +
           tangents.capacity() * sizeof(Vec4) + sourceFace.capacity() * sizeof(uint32_t) +
           primvarBytes;
}

bool isClosedSurface(const MeshDesc& desc) {
    Polygons p = validate(desc);
    weldByPosition(p);
    std::vector<bool> hole(p.counts.size(), false);
    for (int h : p.holes)
        hole[size_t(h)] = true; // a hole face is not there: its edges open the surface
    std::vector<uint64_t> edges;
    edges.reserve(p.indices.size());
    size_t offset = 0;
    for (size_t f = 0; f < p.counts.size(); ++f) {
        const int n = p.counts[f];
        for (int k = 0; k < n && !hole[f]; ++k) {
            const uint32_t a = uint32_t(p.indices[offset + k]),
                           b = uint32_t(p.indices[offset + (k + 1) % n]);
            if (a != b) edges.push_back(uint64_t(std::min(a, b)) << 32 | std::max(a, b));
        }
        offset += size_t(n);
    }
    std::sort(edges.begin(), edges.end());
    for (size_t i = 0; i < edges.size();) {
        size_t j = i;
        while (j < edges.size() && edges[j] == edges[i])
            ++j;
        if (j - i == 1) return false;
        i = j;
    }
    return true;
}

int refineLevelForEdgeLength(const MeshDesc& d, float target) {
    if (!(target > 0) || !std::isfinite(target)) return 0;
    std::vector<float> edges;
    size_t offset = 0;
    for (int n : d.faceVertexCounts) {
        if (n < 0 || offset + size_t(n) > d.faceVertexIndices.size()) break;
        for (int k = 0; k < n; ++k) {
            const int a = d.faceVertexIndices[offset + k],
                      b = d.faceVertexIndices[offset + (k + 1) % n];
            if (a < 0 || b < 0 || size_t(a) >= d.positions.size() ||
                size_t(b) >= d.positions.size())
                continue;
            const float e = glm::length(d.positions[a] - d.positions[b]);
            if (std::isfinite(e) && e > 0) edges.push_back(e);
        }
        offset += size_t(n);
    }
    if (edges.empty()) return 0;
    std::nth_element(edges.begin(), edges.begin() + edges.size() / 2, edges.end());
    const float median = edges[edges.size() / 2];
    return std::clamp(int(std::ceil(std::log2(median / target) - 1e-3f)), 0, 8);
}

TriMesh buildTriMesh(const MeshDesc& desc, RefineStats* stats, const DisplacementFn* displacement,
                     RefineMethod method) {
    const auto t0 = std::chrono::steady_clock::now();
    Polygons p = validate(desc);
    TriMesh out;
    RefineStats st;
    const int level = std::clamp(desc.refineLevel, 0, 8);
    if (desc.refineLevel > 8)
        logWarning("mesh '" + desc.name + "': refine level " + std::to_string(desc.refineLevel) +
                   " clamped to 8");
    const bool displace = displacement && *displacement;
    bool done = false;
    if (desc.scheme != SubdivScheme::None && level > 0 && !p.counts.empty()) {
        if (desc.weldUvSeams || displace) weldByPosition(p);
        const std::string name = desc.name.empty() ? std::string("<unnamed mesh>") : desc.name;
        Topology topology = createTopology(desc, p, name);
        if (topology.refiner && method == RefineMethod::PerFace)
            st.perFace = tessellateLimitSurface(topology, p, level, out);
        done = st.perFace || (topology.refiner && refineUniform(topology, p, level, name, out));
        if (done) {
            st.refined = true;
            st.levelUsed = level;
        } else {
            st.fellBack = true;
            out = TriMesh();
        }
    }
    if (!done) {
        if (displace) weldByPosition(p); // one height per position: seams stay closed
        triangulate(p, out);
    }
    fillMissingNormals(out);
    // Finite inputs can refine to non-finite values (the limit of values near FLT_MAX).
    for (PrimvarChannel& ch : out.primvars)
        for (Vec4& v : ch.corners)
            if (!isFinite(v)) v = Vec4(0);
    if (displace) {
        displaceVertices(out, *displacement, desc.name.empty() ? "<unnamed mesh>" : desc.name);
        st.displaced = true;
        out.tangents.clear(); // authored tangents belong to the undisplaced surface
    }
    if (out.tangents.size() != out.indices.size()) {
        if (desc.needsTangents)
            computeTangents(out);
        else
            out.tangents.clear();
    } else if (st.perFace)
        fixTangents(out);
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (stats) *stats = st;
    return out;
}

void computeTangents(TriMesh& m) {
    const size_t nt = m.triangleCount();
    m.tangents.assign(nt * 3, Vec4(0));
    if (m.uvs.size() != nt * 3) {
        for (size_t c = 0; c < nt * 3; ++c)
            m.tangents[c] = Vec4(Frame(m.normals[c]).t, 1);
        return;
    }
    // Accumulate per vertex, separately for each UV handedness, so mirrored
    // halves sharing a vertex do not cancel each other out.
    std::vector<Vec3> acc[2] = {std::vector<Vec3>(m.positions.size(), Vec3(0)),
                                std::vector<Vec3>(m.positions.size(), Vec3(0))};
    std::vector<float> sign(nt, 1);
    for (size_t t = 0; t < nt; ++t) {
        const uint32_t* i = &m.indices[3 * t];
        const Vec3 e1 = m.positions[i[1]] - m.positions[i[0]];
        const Vec3 e2 = m.positions[i[2]] - m.positions[i[0]];
        const Vec2 d1 = m.uvs[3 * t + 1] - m.uvs[3 * t];
        const Vec2 d2 = m.uvs[3 * t + 2] - m.uvs[3 * t];
        const float det = d1.x * d2.y - d2.x * d1.y;
        if (!(std::abs(det) > 1e-20f)) continue;
        const Vec3 tan = (e1 * d2.y - e2 * d1.y) / det;
        const Vec3 bit = (e2 * d1.x - e1 * d2.x) / det;
        const Vec3 fn = glm::cross(e1, e2);
        sign[t] = glm::dot(glm::cross(fn, tan), bit) < 0 ? -1.0f : 1.0f;
        if (!isFinite(tan)) continue;
        for (int k = 0; k < 3; ++k)
            acc[sign[t] < 0][i[k]] += tan;
    }
    for (size_t t = 0; t < nt; ++t)
        for (int k = 0; k < 3; ++k) {
            const size_t c = 3 * t + k;
            const Vec3& n = m.normals[c];
            Vec3 tv = acc[sign[t] < 0][m.indices[c]];
            tv = tv - n * glm::dot(n, tv);
            m.tangents[c] = Vec4(safeNormalize(tv, Frame(n).t), sign[t]);
        }
}

} // namespace dermis
