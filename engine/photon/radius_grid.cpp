#include "engine/photon/radius_grid.h"

#include <algorithm>

namespace apm {

RadiusGrid::RadiusGrid(const std::vector<abi::Photon>& points, float radius)
    : radius_(radius), inverse_(radius > 0 ? 0.5f / radius : 0.0f) {
    if (!(radius > 0) || !std::isfinite(radius)) return;
    std::vector<std::pair<uint64_t, uint32_t>> keyed(points.size());
    for (size_t i = 0; i < points.size(); ++i) {
        const abi::Float3& p = points[i].position;
        keyed[i] = {key(cell(p.x), cell(p.y), cell(p.z)), static_cast<uint32_t>(i)};
    }
    std::sort(keyed.begin(), keyed.end());
    points_.resize(keyed.size());
    cells_.reserve(keyed.size() / 8 + 1);
    for (size_t a = 0; a < keyed.size(); ++a) {
        const abi::Float3& p = points[keyed[a].second].position;
        points_[a] = {p.x, p.y, p.z, keyed[a].second};
        auto& range = cells_.try_emplace(keyed[a].first, static_cast<uint32_t>(a), 0u)
                          .first->second;
        range.second = static_cast<uint32_t>(a + 1);
    }
}

size_t RadiusGrid::memory_bytes() const {
    // The hash map's nodes: key, range and a next pointer each, plus its bucket array.
    return points_.capacity() * sizeof(Point) +
           cells_.size() * (sizeof(uint64_t) + 2 * sizeof(uint32_t) + sizeof(void*)) +
           cells_.bucket_count() * sizeof(void*);
}

}  // namespace apm
