#include "far_irradiance.h"

#include "grid_cells.h"

#include <algorithm>
#include <cmath>

namespace dermis {

namespace {
uint64_t mix(uint64_t k) { // splitmix64's finaliser: cell keys differ in few bits
    k ^= k >> 30;
    k *= 0xbf58476d1ce4e5b9ull;
    k ^= k >> 27;
    k *= 0x94d049bb133111ebull;
    return k ^ (k >> 31);
}

bool allFinite(const FarValue& v) {
    return dermis::isFinite(v.beyond) && dermis::isFinite(v.transmitted) &&
           dermis::isFinite(v.kept);
}
} // namespace

FarIrradianceField::FarIrradianceField(const std::vector<IrradianceSample>& samples,
                                       const std::vector<FarValue>& value) {
    std::vector<Entry> entries;
    std::vector<FarValue> values;
    std::vector<float> radii;
    entries.reserve(samples.size());
    float minRadius = kInfinity;
    for (size_t i = 0; i < samples.size() && i < value.size(); ++i) {
        const IrradianceSample& s = samples[i];
        const float len = glm::length(s.n);
        const float radius = kSupport * std::sqrt(s.area);
        if (!isFinite(s.p) || !allFinite(value[i]) || !(radius > 0) || !std::isfinite(radius) ||
            !(len > 0.5f) || !std::isfinite(len))
            continue;
        entries.push_back({s.p, 1 / (radius * radius), s.n / len});
        values.push_back(value[i]);
        radii.push_back(radius);
        minRadius = std::min(minRadius, radius);
    }
    std::vector<Entry> fine, coarse;
    std::vector<FarValue> fineValues, coarseValues;
    float fineMax = 0, coarseMax = 0;
    for (size_t i = 0; i < entries.size(); ++i) {
        const bool isFine = radii[i] <= 2 * minRadius;
        (isFine ? fine : coarse).push_back(entries[i]);
        (isFine ? fineValues : coarseValues).push_back(values[i]);
        float& m = isFine ? fineMax : coarseMax;
        m = std::max(m, radii[i]);
    }
    fine_.build(fine, fineValues, fineMax);
    coarse_.build(coarse, coarseValues, coarseMax);
}

void FarIrradianceField::Level::build(const std::vector<Entry>& all,
                                      const std::vector<FarValue>& allValues, float maxRadius) {
    if (all.empty()) return;
    cellSize = 2 * maxRadius;
    const GridCells grid{cellSize};
    std::vector<std::pair<uint64_t, uint32_t>> keyed(all.size());
    for (size_t i = 0; i < all.size(); ++i)
        keyed[i] = {GridCells::key(grid.cellOf(all[i].p)), uint32_t(i)};
    std::sort(keyed.begin(), keyed.end()); // by key, then by index: independent of threads
    entries.resize(all.size());
    values.resize(all.size());
    size_t cells = 0;
    for (size_t i = 0; i < keyed.size(); ++i) {
        entries[i] = all[keyed[i].second];
        values[i] = allValues[keyed[i].second];
        cells += i == 0 || keyed[i].first != keyed[i - 1].first;
    }
    size_t size = 16;
    while (size < 2 * cells)
        size *= 2;
    table.assign(size, Slot{});
    for (size_t i = 0; i < keyed.size();) {
        size_t j = i;
        while (j < keyed.size() && keyed[j].first == keyed[i].first)
            ++j;
        size_t h = mix(keyed[i].first) & (size - 1);
        while (table[h].key != kEmpty)
            h = (h + 1) & (size - 1);
        table[h] = {keyed[i].first, uint32_t(i), uint32_t(j - i)};
        i = j;
    }
}

const FarIrradianceField::Level::Slot* FarIrradianceField::Level::find(uint64_t key) const {
    const size_t mask = table.size() - 1;
    for (size_t h = mix(key) & mask;; h = (h + 1) & mask) {
        if (table[h].key == key) return &table[h];
        if (table[h].key == kEmpty) return nullptr; // the table is at most half full
    }
}

float FarIrradianceField::Level::gather(const Vec3& x, const Vec3& n, FarValue* sum) const {
    if (entries.empty()) return 0;
    // The 2 x 2 x 2 cells nearest x: those within half a cell of it on every axis.
    const GridCells grid{cellSize};
    const glm::ivec3 lo = grid.cellOf(x - Vec3(0.5f * cellSize));
    float weight = 0;
    for (int k = 0; k < 8; ++k) {
        const glm::ivec3 c = lo + glm::ivec3(k & 1, (k >> 1) & 1, (k >> 2) & 1);
        const Slot* slot = find(GridCells::key(c));
        if (!slot) continue;
        for (uint32_t i = slot->first; i < slot->first + slot->count; ++i) {
            const Entry& e = entries[i];
            const float u = glm::dot(x - e.p, x - e.p) * e.invRadius2;
            const float facing = 2 * glm::dot(e.n, n) - 1; // 0 at 60 degrees, 1 when aligned
            if (!(u < 1) || !(facing > 0)) continue;
            const float w = (1 - u) * (1 - u) * facing;
            const FarValue& v = values[i];
            sum->beyond += w * v.beyond;
            sum->transmitted += w * v.transmitted;
            sum->kept += w * v.kept;
            weight += w;
        }
    }
    return weight;
}

bool FarIrradianceField::interpolate(const Vec3& x, const Vec3& n, FarValue* out) const {
    for (const Level* level : {&fine_, &coarse_}) {
        FarValue sum{RGB(0), RGB(0), RGB(0)};
        const float weight = level->gather(x, n, &sum);
        if (weight > 1e-8f) { // a mean of finite values, not one of vanishing weights
            *out = {sum.beyond / weight, sum.transmitted / weight, sum.kept / weight};
            return true;
        }
    }
    return false;
}

size_t FarIrradianceField::size() const {
    return fine_.entries.size() + coarse_.entries.size();
}

size_t FarIrradianceField::bytes() const {
    size_t b = 0;
    for (const Level* level : {&fine_, &coarse_})
        b += level->entries.size() * (sizeof(Entry) + sizeof(FarValue)) +
             level->table.size() * sizeof(Level::Slot);
    return b;
}

} // namespace dermis
