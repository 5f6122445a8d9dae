#include "walk_profile.h"

#include "core/log.h"
#include "core/rng.h"
#include "core/sampling.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace dermis {

namespace {
#include "walk_profile_table.inc"

using Grid = WalkTableGrid;
static_assert(sizeof(kWalkTableReflectance) / sizeof(float) == Grid::kAlbedos &&
                  sizeof(kWalkTableWithin) / sizeof(float) == Grid::kAlbedos * Grid::kRadii &&
                  sizeof(kWalkTableSlabTransmittance) / sizeof(float) ==
                      Grid::kAlbedos * Grid::kThicknesses &&
                  sizeof(kWalkTableSlabReflectance) == sizeof(kWalkTableSlabTransmittance),
              "walk_profile_table.inc is of another grid: run `dermis-bench walk-table`");

const float kLogRadiusSpan = std::log(Grid::kMaxRadius / Grid::kMinRadius);

// Columns of the radius grid per unit of log radius.
const float kColumnsPerLog = float(Grid::kRadii - 1) / kLogRadiusSpan;
const float kLogThicknessSpan = std::log(Grid::kMaxThickness / Grid::kMinThickness);
const float kThicknessColumnsPerLog = float(Grid::kThicknesses - 1) / kLogThicknessSpan;

// Column coordinate (0 to kRadii - 1) of rho mean free paths, rho within the grid.
float columnOf(float rho) {
    return std::log(rho / Grid::kMinRadius) / kLogRadiusSpan * float(Grid::kRadii - 1);
}

// The slab table's column coordinate of tau mean free paths, clamped to the grid (NaN: 0).
float thicknessColumnOf(float tau) {
    if (!(tau > Grid::kMinThickness)) return 0;
    const float x =
        std::log(tau / Grid::kMinThickness) / kLogThicknessSpan * float(Grid::kThicknesses - 1);
    return std::clamp(x, 0.0f, float(Grid::kThicknesses - 1));
}

// One walk from the point of entry at the origin, into z < 0, in mean free paths: where it
// crosses z = 0 again and after how many scattering events (events < 0: not within
// kMaxEvents).
struct Exit {
    float radius = 0;
    int events = -1;
};
// With a bottom face at z = -thickness (infinite: a half-space), `through` says which face it
// leaves by.
struct SlabExit : Exit {
    bool through = false;
};
SlabExit walkOnce(Rng& rng, double thickness = kInfinity) {
    const Vec3 c = sampleCosineHemisphere(Vec2(rng.next(), rng.next()));
    glm::dvec3 p(0), d(c.x, c.y, -std::max(c.z, 1e-6f)); // never along the boundary
    for (int k = 0; k < Grid::kMaxEvents; ++k) {
        const double t = -std::log(std::max(1.0 - double(rng.next()), 1e-300));
        const double z = p.z + t * d.z;
        if (z >= 0 || z <= -thickness) { // leaves before the next event
            const double s = ((z >= 0 ? 0 : -thickness) - p.z) / d.z;
            SlabExit e;
            e.radius = float(std::hypot(p.x + s * d.x, p.y + s * d.y));
            e.events = k;
            e.through = z < 0;
            return e;
        }
        p += t * d;
        d = glm::dvec3(sampleUniformSphere(Vec2(rng.next(), rng.next())));
    }
    return {};
}

// The slab columns: for each thickness, the fractions leaving by the top and by the bottom at
// every albedo row, from `walks` walks of its own (streams after the half-space's).
void simulateSlabs(WalkTable& table, int walks, uint64_t seed) {
    const size_t cells = size_t(Grid::kAlbedos) * Grid::kThicknesses;
    table.slabWalks = walks;
    table.slabReflectance.assign(cells, 0.0f);
    table.slabTransmittance.assign(cells, 0.0f);
    for (int j = 0; j < Grid::kThicknesses; ++j) {
        const double thickness = Grid::thicknessOfColumn(j);
        std::vector<SlabExit> exits(static_cast<size_t>(walks));
        tbb::parallel_for(0, walks, [&](int i) {
            Rng rng(seed, (uint64_t(j + 1) << 40) + uint64_t(i));
            exits[size_t(i)] = walkOnce(rng, thickness);
        });
        // Exits counted by scattering events, per face: integer counts, so the sums below are
        // the same however the walks were scheduled.
        std::vector<int> events[2];
        for (const SlabExit& e : exits)
            if (e.events >= 0) events[e.through].push_back(e.events);
        tbb::parallel_for(0, Grid::kAlbedos, [&](int i) {
            const double albedo = Grid::albedoOfRow(i);
            for (int face = 0; face < 2; ++face) {
                double sum = 0;
                for (int k : events[face])
                    sum += std::pow(albedo, k);
                (face ? table.slabTransmittance
                      : table.slabReflectance)[size_t(i) * Grid::kThicknesses + size_t(j)] =
                    float(sum / walks);
            }
        });
    }
}
} // namespace

float WalkTableGrid::albedoOfRow(int i) {
    const float x = float(i) / float(kAlbedos - 1);
    return 1 - x * x;
}

float WalkTableGrid::radiusOfColumn(int j) {
    return kMinRadius * std::exp(kLogRadiusSpan * float(j) / float(kRadii - 1));
}

float WalkTableGrid::thicknessOfColumn(int j) {
    return kMinThickness * std::exp(kLogThicknessSpan * float(j) / float(kThicknesses - 1));
}

WalkTable simulateWalkTable(int walks, int slabWalks, uint64_t seed) {
    walks = std::max(walks, 1);
    std::vector<Exit> exits(size_t(walks), Exit{});
    // One random stream per walk: the same exits on any thread count.
    tbb::parallel_for(0, walks, [&](int i) {
        Rng rng(seed, uint64_t(i));
        exits[size_t(i)] = walkOnce(rng);
    });
    exits.erase(
        std::remove_if(exits.begin(), exits.end(), [](const Exit& e) { return e.events < 0; }),
        exits.end());
    std::sort(exits.begin(), exits.end(),
              [](const Exit& a, const Exit& b) { return a.radius < b.radius; });
    WalkTable table;
    table.walks = walks;
    table.seed = seed;
    table.reflectance.assign(Grid::kAlbedos, 0.0f);
    table.within.assign(size_t(Grid::kAlbedos) * Grid::kRadii, 1.0f);
    std::array<float, Grid::kRadii> columnRadius;
    for (int j = 0; j < Grid::kRadii; ++j)
        columnRadius[size_t(j)] = Grid::radiusOfColumn(j);
    tbb::parallel_for(0, Grid::kAlbedos, [&](int i) {
        const double albedo = Grid::albedoOfRow(i);
        std::vector<double> cumulative(Grid::kRadii, 0.0);
        double sum = 0;
        int column = 0;
        for (const Exit& e : exits) {
            while (column < Grid::kRadii && e.radius > columnRadius[size_t(column)])
                cumulative[size_t(column++)] = sum;
            sum += std::pow(albedo, e.events);
        }
        for (; column < Grid::kRadii; ++column)
            cumulative[size_t(column)] = sum;
        table.reflectance[size_t(i)] = float(sum / walks);
        if (sum > 0) // else nothing leaves: all of it "within", far fraction 0
            for (int j = 0; j < Grid::kRadii; ++j)
                table.within[size_t(i) * Grid::kRadii + size_t(j)] =
                    float(cumulative[size_t(j)] / sum);
    });
    simulateSlabs(table, std::max(slabWalks, 1), seed);
    return table;
}

std::string walkTableSource(const WalkTable& table) {
    std::string s =
        fmt("// The random walk's radial exit profile in a half-space (render/walk_profile.h):\n"
            "// %d walks, and %d per slab thickness, seed %llu. Generated by `dermis-bench "
            "walk-table`:\n"
            "// do not edit.\n"
            "// clang-format off\n"
            "constexpr int kWalkTableWalks = %d;\n"
            "constexpr int kWalkTableSlabWalks = %d;\n"
            "constexpr unsigned long long kWalkTableSeed = %lluull;\n",
            table.walks, table.slabWalks, (unsigned long long)table.seed, table.walks,
            table.slabWalks, (unsigned long long)table.seed);
    auto row = [&s](const float* v, int n) {
        for (int j = 0; j < n; ++j)
            s += fmt("%s%.7g,%s", j % 8 == 0 ? "    " : " ", double(v[j]),
                     j % 8 == 7 || j == n - 1 ? "\n" : "");
    };
    s += fmt("constexpr float kWalkTableReflectance[%d] = {\n", Grid::kAlbedos);
    row(table.reflectance.data(), Grid::kAlbedos);
    s += "};\n";
    s += fmt("constexpr float kWalkTableWithin[%d][%d] = {\n", Grid::kAlbedos, Grid::kRadii);
    for (int i = 0; i < Grid::kAlbedos; ++i) {
        s += fmt("  { // albedo %.6g\n", double(Grid::albedoOfRow(i)));
        row(table.within.data() + size_t(i) * Grid::kRadii, Grid::kRadii);
        s += "  },\n";
    }
    s += "};\n";
    for (const auto& [name, values] : {std::pair{"Reflectance", &table.slabReflectance},
                                       std::pair{"Transmittance", &table.slabTransmittance}}) {
        s += fmt("constexpr float kWalkTableSlab%s[%d][%d] = {\n", name, Grid::kAlbedos,
                 Grid::kThicknesses);
        for (int i = 0; i < Grid::kAlbedos; ++i) {
            s += fmt("  { // albedo %.6g\n", double(Grid::albedoOfRow(i)));
            row(values->data() + size_t(i) * Grid::kThicknesses, Grid::kThicknesses);
            s += "  },\n";
        }
        s += "};\n";
    }
    s += "// clang-format on\n";
    return s;
}

const WalkTable& committedWalkTable() {
    static const WalkTable table = [] {
        WalkTable t;
        t.walks = kWalkTableWalks;
        t.seed = kWalkTableSeed;
        t.reflectance.assign(std::begin(kWalkTableReflectance), std::end(kWalkTableReflectance));
        for (const auto& r : kWalkTableWithin)
            t.within.insert(t.within.end(), std::begin(r), std::end(r));
        t.slabWalks = kWalkTableSlabWalks;
        for (const auto& r : kWalkTableSlabReflectance)
            t.slabReflectance.insert(t.slabReflectance.end(), std::begin(r), std::end(r));
        for (const auto& r : kWalkTableSlabTransmittance)
            t.slabTransmittance.insert(t.slabTransmittance.end(), std::begin(r), std::end(r));
        return t;
    }();
    return table;
}

WalkProfile::WalkProfile(const Medium& m, const WalkTable& table) {
    for (int c = 0; c < 3; ++c) {
        // Kept within 1e-12 to 1e30 per scene unit, so that r sigma_t and sigma_t^2 stay finite.
        const float st = m.sigmaT[c];
        sigmaT_[c] = std::isfinite(st) ? std::clamp(st, 1e-12f, 1e30f) : st > 0 ? 1e30f : 1e-12f;
        const float ratio = m.sigmaS[c] / sigmaT_[c];
        const float albedo = std::isfinite(ratio) ? std::clamp(ratio, 0.0f, 1.0f) : 0.0f;
        const float u = std::sqrt(1 - albedo) * float(Grid::kAlbedos - 1);
        const int i = std::min(int(u), Grid::kAlbedos - 2);
        const float f = u - float(i);
        const float* lo = table.within.data() + size_t(i) * Grid::kRadii;
        const float* hi = lo + Grid::kRadii;
        for (int j = 0; j < Grid::kRadii; ++j)
            within_[c][size_t(j)] = lo[j] + f * (hi[j] - lo[j]);
        for (int j = 0; j < Grid::kThicknesses; ++j) {
            const size_t a = size_t(i) * Grid::kThicknesses + size_t(j), b = a + Grid::kThicknesses;
            slabR_[c][size_t(j)] = table.slabReflectance[a] +
                                   f * (table.slabReflectance[b] - table.slabReflectance[a]);
            slabT_[c][size_t(j)] = table.slabTransmittance[a] +
                                   f * (table.slabTransmittance[b] - table.slabTransmittance[a]);
        }
        reflectance_[c] = table.reflectance[size_t(i)] +
                          f * (table.reflectance[size_t(i) + 1] - table.reflectance[size_t(i)]);
        // rd within the grid: R (dF / d ln rho) / (2 pi r^2), column j = ln(r sigma_t / min)
        // times kColumnsPerLog.
        columnOffset_[c] = std::log(sigmaT_[c] / Grid::kMinRadius) * kColumnsPerLog;
        for (int j = 0; j + 1 < Grid::kRadii; ++j)
            rdSlope_[c][size_t(j)] = double(reflectance_[c]) *
                                     (within_[c][size_t(j) + 1] - within_[c][size_t(j)]) *
                                     kColumnsPerLog / (2 * kPi);
        // The transmission density likewise: -dT / d ln tau / (2 pi r^2).
        thicknessOffset_[c] = std::log(sigmaT_[c] / Grid::kMinThickness) * kThicknessColumnsPerLog;
        for (int j = 0; j + 1 < Grid::kThicknesses; ++j)
            tdSlope_[c][size_t(j)] =
                std::max(slabT_[c][size_t(j)] - slabT_[c][size_t(j) + 1], 0.0f) *
                double(kThicknessColumnsPerLog) / (2 * kPi);
    }
}

RGB WalkProfile::fractionWithin(float radius) const {
    RGB out;
    for (int c = 0; c < 3; ++c) {
        const auto& w = within_[c];
        const float rho = std::max(radius, 0.0f) * sigmaT_[c];
        if (!(rho < Grid::kMaxRadius)) // beyond: the tail of a profile falling as 1 / r^3
            out[c] = rho < kInfinity ? 1 - (1 - w.back()) * Grid::kMaxRadius / rho : 1.0f;
        else if (rho < Grid::kMinRadius) // within: an even disc
            out[c] = w.front() * (rho / Grid::kMinRadius) * (rho / Grid::kMinRadius);
        else {
            const float x = columnOf(rho);
            const int j = std::min(int(x), Grid::kRadii - 2);
            out[c] = w[size_t(j)] + (x - float(j)) * (w[size_t(j) + 1] - w[size_t(j)]);
        }
    }
    return out;
}

RGB WalkProfile::rd(float r) const {
    // The reflectance times the derivative of the fraction within, per unit area:
    // R sigma_t^2 (dF / d rho) / (2 pi rho), the same three pieces as fractionWithin(). Within
    // the grid that is rdSlope_ / r^2, and log r is taken once for the three channels (the
    // hybrid's set-up evaluates this at every octree node it visits).
    RGB out;
    const float logR = r > 0 ? std::log(r) : -kInfinity;
    const double invR2 = 1 / (double(r) * r);
    for (int c = 0; c < 3; ++c) {
        const auto& w = within_[c];
        const float rho = std::max(r, 0.0f) * sigmaT_[c];
        double v;
        if (!(rho < Grid::kMaxRadius))
            v = rho < kInfinity ? double(reflectance_[c]) * (1 - w.back()) * Grid::kMaxRadius *
                                      sigmaT_[c] * sigmaT_[c] / (2 * kPi * double(rho) * rho * rho)
                                : 0.0;
        else if (rho < Grid::kMinRadius)
            v = double(reflectance_[c]) * w.front() * sigmaT_[c] * sigmaT_[c] /
                (kPi * Grid::kMinRadius * Grid::kMinRadius);
        else {
            const float x = logR * kColumnsPerLog + columnOffset_[c];
            const int j = std::clamp(int(x), 0, Grid::kRadii - 2);
            v = rdSlope_[c][size_t(j)] * invR2;
        }
        out[c] = float(std::clamp(v, 0.0, double(std::numeric_limits<float>::max())));
    }
    return out;
}

float WalkProfile::slabAt(const SlabRow& row, float thickness, int c) const {
    const float x = thicknessColumnOf(std::max(thickness, 0.0f) * sigmaT_[c]);
    const int j = std::min(int(x), Grid::kThicknesses - 2);
    return row[size_t(j)] + (x - float(j)) * (row[size_t(j) + 1] - row[size_t(j)]);
}

RGB WalkProfile::slabTransmittance(float thickness) const {
    RGB out;
    for (int c = 0; c < 3; ++c) // nothing beyond the thickest column: its T is below 1e-9
        out[c] = thickness * sigmaT_[c] < Grid::kMaxThickness ? slabAt(slabT_[c], thickness, c) : 0;
    return out;
}

RGB WalkProfile::slabReflectance(float thickness) const {
    RGB out;
    for (int c = 0; c < 3; ++c)
        out[c] = slabAt(slabR_[c], thickness, c);
    return out;
}

RGB WalkProfile::transmissionDensity(float r) const {
    // Within the grid, tdSlope_ / r^2 (the sigma_t^2 of the density in mean free paths and the
    // 1 / tau^2 of d tau / (2 pi tau) cancel), log r taken once for the three channels.
    RGB out;
    const float logR = r > 0 ? std::log(r) : -kInfinity;
    for (int c = 0; c < 3; ++c) {
        // Thinner than the first column: its slope at the first column's thickness (T is
        // smooth there); thicker than the last: nothing.
        const float tau = std::max(r, 0.0f) * sigmaT_[c];
        if (!(tau < Grid::kMaxThickness)) {
            out[c] = 0;
            continue;
        }
        const bool thin = !(tau > Grid::kMinThickness);
        const float x = thin ? 0 : logR * kThicknessColumnsPerLog + thicknessOffset_[c];
        const int j = std::clamp(int(x), 0, Grid::kThicknesses - 2);
        const double r2 = thin ? double(Grid::kMinThickness) * Grid::kMinThickness /
                                     (double(sigmaT_[c]) * sigmaT_[c])
                               : double(r) * r;
        out[c] = float(std::clamp(tdSlope_[c][size_t(j)] / r2, 0.0,
                                  double(std::numeric_limits<float>::max())));
    }
    return out;
}

RGB WalkProfile::reflectanceKept(const RGB& transmittance) const {
    RGB out(1);
    for (int c = 0; c < 3; ++c) {
        const auto &t = slabT_[c], &r = slabR_[c];
        const float want = transmittance[c];
        if (!(want > t.back()) || !(reflectance_[c] > 0)) continue; // thick, or NaN: all kept
        // T falls with thickness: the thinnest column from the thick end that still lets
        // `want` through, and linear between it and the next.
        int j = Grid::kThicknesses - 2;
        while (j > 0 && t[size_t(j)] < want)
            --j;
        const float span = t[size_t(j)] - t[size_t(j) + 1];
        const float f = span > 0 ? std::clamp((t[size_t(j)] - want) / span, 0.0f, 1.0f) : 0.0f;
        const float slab = r[size_t(j)] + f * (r[size_t(j) + 1] - r[size_t(j)]);
        out[c] = std::clamp(slab / reflectance_[c], 0.0f, 1.0f);
    }
    return out;
}

} // namespace dermis
