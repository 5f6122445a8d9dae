#include "bake.h"

#include "render/world.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>

namespace dermis {

namespace {

constexpr int kMaxBakeSide = 32768;
constexpr std::pair<int, int> kNeighbours[8] = {{-1, 0},  {1, 0},  {0, -1}, {0, 1},
                                                {-1, -1}, {1, -1}, {-1, 1}, {1, 1}};

// Union-find over triangles: charts are triangles connected through edges whose two corners
// have the same positions and the same uvs on both sides.
struct DisjointSets {
    std::vector<uint32_t> parent;
    explicit DisjointSets(size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    uint32_t find(uint32_t a) {
        while (parent[a] != a)
            a = parent[a] = parent[parent[a]];
        return a;
    }
    void unite(uint32_t a, uint32_t b) {
        a = find(a);
        b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
};

uint32_t bitsOf(float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}

std::vector<int> chartOfTriangles(const TriMesh& m, int* chartCount) {
    const size_t tris = m.triangleCount();
    DisjointSets sets(tris);
    using Corner = std::tuple<uint32_t, uint32_t, uint32_t, uint32_t, uint32_t>; // position, uv
    auto corner = [&](size_t t, int k) {
        const Vec3& p = m.positions[m.indices[3 * t + k]];
        const Vec2& uv = m.uvs[3 * t + k];
        return Corner{bitsOf(p.x), bitsOf(p.y), bitsOf(p.z), bitsOf(uv.x), bitsOf(uv.y)};
    };
    std::map<std::pair<Corner, Corner>, uint32_t> edges;
    for (size_t t = 0; t < tris; ++t)
        for (int k = 0; k < 3; ++k) {
            Corner a = corner(t, k), b = corner(t, (k + 1) % 3);
            if (b < a) std::swap(a, b);
            const auto [it, added] = edges.emplace(std::make_pair(a, b), uint32_t(t));
            if (!added) sets.unite(it->second, uint32_t(t));
        }
    std::vector<int> chart(tris);
    std::map<uint32_t, int> ids;
    for (size_t t = 0; t < tris; ++t)
        chart[t] = ids.emplace(sets.find(uint32_t(t)), int(ids.size())).first->second;
    *chartCount = int(ids.size());
    return chart;
}

// Mean curvature per vertex: the area-weighted mean over its triangles of the edges' normal
// curvature estimates (n_b - n_a) . (p_b - p_a) / |p_b - p_a|^2 (exact on a sphere).
std::vector<float> vertexCurvature(const TriMesh& m) {
    std::vector<double> sum(m.positions.size(), 0), weight(m.positions.size(), 0);
    for (size_t t = 0; t < m.triangleCount(); ++t) {
        const uint32_t* idx = &m.indices[3 * t];
        const Vec3 p[3] = {m.positions[idx[0]], m.positions[idx[1]], m.positions[idx[2]]};
        const float area = 0.5f * glm::length(glm::cross(p[1] - p[0], p[2] - p[0]));
        if (!(area > 0) || !std::isfinite(area)) continue;
        double k = 0;
        int edges = 0;
        for (int e = 0; e < 3; ++e) {
            const Vec3 dp = p[(e + 1) % 3] - p[e];
            const Vec3 dn = m.normals[3 * t + (e + 1) % 3] - m.normals[3 * t + e];
            const float len2 = glm::dot(dp, dp);
            if (len2 > 0 && std::isfinite(len2)) {
                k += glm::dot(dn, dp) / len2;
                ++edges;
            }
        }
        if (!edges) continue;
        for (int c = 0; c < 3; ++c) {
            sum[idx[c]] += area * k / edges;
            weight[idx[c]] += area;
        }
    }
    std::vector<float> out(m.positions.size(), 0);
    for (size_t v = 0; v < out.size(); ++v)
        if (weight[v] > 0) out[v] = float(sum[v] / weight[v]);
    return out;
}

} // namespace

bool bakeMesh(const TriMesh& m, const BakeParams& p, BakeResult& out,
              std::vector<std::string>& errors, const ProgressFn& progress) {
    if (p.width < 1 || p.height < 1 || p.width > kMaxBakeSide || p.height > kMaxBakeSide)
        errors.push_back("bake size " + std::to_string(p.width) + "x" + std::to_string(p.height) +
                         " is not usable (1 to " + std::to_string(kMaxBakeSide) + " per side)");
    if (p.padding < 0 || p.padding > 1024)
        errors.push_back("bake padding " + std::to_string(p.padding) +
                         " is out of range (0 to 1024)");
    if (m.uvs.size() != 3 * m.triangleCount() || m.triangleCount() == 0)
        errors.push_back("the mesh has no texture coordinates to bake into");
    if (!errors.empty()) return false;

    const int W = p.width, H = p.height;
    const size_t texels = size_t(W) * H;
    int chartCount = 0;
    reportProgress(progress, "charts", 0);
    const std::vector<int> triChart = chartOfTriangles(m, &chartCount);
    const std::vector<float> curv = vertexCurvature(m);

    // Per texel: the triangle and barycentrics of its centre (the first triangle wins where
    // uvs overlap; overlaps are counted).
    std::vector<int32_t> owner(texels, -1);
    std::vector<Vec3> bary(texels);
    std::vector<uint8_t> hits(texels, 0);
    std::vector<double> texelSizes;
    reportProgress(progress, "rasterise", 0);
    for (size_t t = 0; t < m.triangleCount(); ++t) {
        const Vec2 uv[3] = {m.uvs[3 * t], m.uvs[3 * t + 1], m.uvs[3 * t + 2]};
        Vec2 q[3];
        for (int k = 0; k < 3; ++k)
            q[k] = Vec2(uv[k].x * W, uv[k].y * H);
        if (!isFinite(Vec3(q[0], 0)) || !isFinite(Vec3(q[1], 0)) || !isFinite(Vec3(q[2], 0)))
            continue;
        const float area2 =
            (q[1].x - q[0].x) * (q[2].y - q[0].y) - (q[2].x - q[0].x) * (q[1].y - q[0].y);
        if (!(std::abs(area2) > 1e-12f)) continue; // degenerate in uv
        {
            const uint32_t* idx = &m.indices[3 * t];
            const float worldArea =
                0.5f * glm::length(glm::cross(m.positions[idx[1]] - m.positions[idx[0]],
                                              m.positions[idx[2]] - m.positions[idx[0]]));
            if (worldArea > 0 && std::isfinite(worldArea))
                texelSizes.push_back(std::sqrt(worldArea / (0.5 * std::abs(area2))));
        }
        const int x0 = std::max(0, int(std::floor(std::min({q[0].x, q[1].x, q[2].x}))));
        const int x1 = std::min(W - 1, int(std::ceil(std::max({q[0].x, q[1].x, q[2].x}))));
        const int y0 = std::max(0, int(std::floor(std::min({q[0].y, q[1].y, q[2].y}))));
        const int y1 = std::min(H - 1, int(std::ceil(std::max({q[0].y, q[1].y, q[2].y}))));
        const float eps = -1e-5f; // texel centres on a shared edge go to both sides' first
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const Vec2 c(x + 0.5f, y + 0.5f);
                const float w0 =
                    ((q[1].x - c.x) * (q[2].y - c.y) - (q[2].x - c.x) * (q[1].y - c.y)) / area2;
                const float w1 =
                    ((q[2].x - c.x) * (q[0].y - c.y) - (q[0].x - c.x) * (q[2].y - c.y)) / area2;
                const float w2 = 1 - w0 - w1;
                if (w0 < eps || w1 < eps || w2 < eps) continue;
                const size_t i = size_t(y) * W + x;
                if (hits[i] < 255) ++hits[i];
                if (owner[i] >= 0) continue;
                owner[i] = int32_t(t);
                bary[i] = Vec3(w0, w1, w2);
            }
        if ((t & 4095) == 0) reportProgress(progress, "rasterise", double(t) / m.triangleCount());
    }
    if (texelSizes.empty()) {
        errors.push_back("no triangle of the mesh covers any area in uv space");
        return false;
    }

    // Dilation: padding rings, each empty texel taking a filled 8-neighbour's source.
    std::vector<int32_t> source(texels, -1); // texel whose triangle and barycentrics to use
    for (size_t i = 0; i < texels; ++i)
        if (owner[i] >= 0) source[i] = int32_t(i);
    for (int ring = 0; ring < p.padding; ++ring) {
        std::vector<int32_t> next = source;
        tbb::parallel_for(0, H, [&](int y) {
            for (int x = 0; x < W; ++x) {
                const size_t i = size_t(y) * W + x;
                if (source[i] >= 0) continue;
                // Edge neighbours before diagonal ones: a padded texel copies the chart texel
                // straight across the border where there is one.
                for (const auto& [dx, dy] : kNeighbours) {
                    const int nx = x + dx, ny = y + dy;
                    if (nx < 0 || ny < 0 || nx >= W || ny >= H) continue;
                    const int32_t s = source[size_t(ny) * W + nx];
                    if (s >= 0) {
                        next[i] = s;
                        break;
                    }
                }
            }
        });
        source.swap(next);
    }

    reportProgress(progress, "interpolate", 0);
    out.normal = Image(W, H, 3);
    out.position = Image(W, H, 3);
    out.tangent = Image(W, H, 4);
    out.curvature = Image(W, H, 1);
    out.charts.width = W;
    out.charts.height = H;
    out.charts.ids.assign(texels, -1);
    size_t covered = 0, overlapped = 0;
    for (size_t i = 0; i < texels; ++i) {
        covered += owner[i] >= 0;
        overlapped += hits[i] > 1;
    }
    tbb::parallel_for(0, H, [&](int y) {
        for (int x = 0; x < W; ++x) {
            const size_t i = size_t(y) * W + x;
            if (source[i] < 0) {
                out.normal.setRgb(x, y, defaultNormal());
                out.tangent.at(x, y)[0] = 1;
                out.tangent.at(x, y)[3] = 1;
                continue;
            }
            const size_t t = size_t(owner[source[i]]);
            const Vec3 b = bary[source[i]];
            const uint32_t* idx = &m.indices[3 * t];
            const size_t c = 3 * t;
            const Vec3 pos =
                b.x * m.positions[idx[0]] + b.y * m.positions[idx[1]] + b.z * m.positions[idx[2]];
            const Vec3 n =
                safeNormalize(b.x * m.normals[c] + b.y * m.normals[c + 1] + b.z * m.normals[c + 2],
                              defaultNormal());
            Vec3 tg(1, 0, 0);
            float handed = 1;
            if (m.tangents.size() == m.normals.size()) {
                const Vec4 t4 =
                    b.x * m.tangents[c] + b.y * m.tangents[c + 1] + b.z * m.tangents[c + 2];
                tg = safeNormalize(Vec3(t4) - n * glm::dot(n, Vec3(t4)), Frame(n).t);
                handed = m.tangents[c].w < 0 ? -1.0f : 1.0f;
            }
            out.normal.setRgb(x, y, n);
            out.position.setRgb(x, y, pos);
            float* tp = out.tangent.at(x, y);
            tp[0] = tg.x;
            tp[1] = tg.y;
            tp[2] = tg.z;
            tp[3] = handed;
            out.curvature.at(x, y)[0] =
                b.x * curv[idx[0]] + b.y * curv[idx[1]] + b.z * curv[idx[2]];
            if (owner[i] >= 0) out.charts.ids[i] = triChart[t];
        }
    });
    std::nth_element(texelSizes.begin(), texelSizes.begin() + texelSizes.size() / 2,
                     texelSizes.end());
    out.texelWorldSize = texelSizes[texelSizes.size() / 2];
    out.coverage = double(covered) / double(texels);
    out.overlapFraction = covered ? double(overlapped) / double(covered) : 0;
    out.chartCount = chartCount;
    reportProgress(progress, "interpolate", 1);
    return true;
}

bool projectFromSource(const TriMesh& source, float maxDistance, BakeResult& bake,
                       std::vector<std::string>& errors, const ProgressFn& progress) {
    if (source.triangleCount() == 0) errors.push_back("bake source: no triangles to project");
    if (!(maxDistance > 0) || !std::isfinite(maxDistance))
        errors.push_back("bake source: the projection distance must be a positive number");
    if (!errors.empty()) return false;
    SceneDesc scene;
    MeshDesc m;
    m.name = "bake source";
    m.positions = source.positions;
    m.faceVertexCounts.assign(source.triangleCount(), 3);
    m.faceVertexIndices.assign(source.indices.begin(), source.indices.end());
    m.normals = source.normals;
    m.normalsFaceVarying = true;
    m.weldUvSeams = false;
    scene.meshes.push_back(std::move(m));
    scene.instances.push_back(InstanceDesc());
    World world;
    std::string err;
    if (!world.build(scene, WorldOptions(), &err)) {
        errors.push_back("bake source: " + err);
        return false;
    }
    const int w = bake.normal.width, h = bake.normal.height;
    std::atomic<size_t> hits{0}, texels{0};
    reportProgress(progress, "project", 0);
    tbb::parallel_for(0, h, [&](int y) {
        for (int x = 0; x < w; ++x) {
            if (bake.charts.ids[size_t(y) * w + x] < 0) continue;
            texels++;
            const Vec3 n = bake.normal.rgb(x, y), p = bake.position.rgb(x, y);
            Ray ray;
            ray.o = p + maxDistance * n;
            ray.d = -n;
            ray.tMax = 2 * maxDistance;
            SurfaceHit hit;
            if (!world.intersect(ray, &hit)) continue;
            bake.normal.setRgb(x, y, hit.ns);
            bake.position.setRgb(x, y, hit.p);
            hits++;
        }
    });
    reportProgress(progress, "project", 1);
    bake.projectedFraction = texels ? double(hits) / double(texels) : 0;
    return true;
}

} // namespace dermis
