// A uniform grid for fixed-radius neighbour queries over photon records: the irradiance
// cache's smooth field asks for every record within one fixed radius h, about 24 at a
// time, 10^6 times a render. A grid of cell 2h answers that from the 2 x 2 x 2 cells the
// ball overlaps, with the points of each cell contiguous in memory: 6x faster than the
// k-nearest kd-tree search on the same points (docs/PERFORMANCE.md).
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "apm/abi.h"
#include "engine/scene/vec3.h"

namespace apm {

class RadiusGrid {
  public:
    RadiusGrid() = default;
    // The grid over `points`' positions, for queries of radius `radius`.
    RadiusGrid(const std::vector<abi::Photon>& points, float radius);

    bool empty() const { return points_.empty(); }
    // Points per non-empty cell: where it is large (a radius near the scene's size) a
    // query scans most of the points and a kd-tree is the better search.
    double mean_occupancy() const {
        return cells_.empty() ? 0.0 : static_cast<double>(points_.size()) / cells_.size();
    }
    size_t memory_bytes() const;

    // Calls f(index, dist2) for every point with dist2 < radius^2 of x, dist2 summed
    // over x, y, z in that order as nanoflann's L2 metric does, so that the squared
    // distances equal the kd-tree's bit for bit. No particular order.
    template <class F>
    void query(Vec3 x, F&& f) const {
        if (points_.empty()) return;
        const int64_t lo[3] = {cell(x.x - radius_), cell(x.y - radius_),
                               cell(x.z - radius_)};
        const int64_t hi[3] = {cell(x.x + radius_), cell(x.y + radius_),
                               cell(x.z + radius_)};
        const float r2 = radius_ * radius_;
        for (int64_t i = lo[0]; i <= hi[0]; ++i)
            for (int64_t j = lo[1]; j <= hi[1]; ++j)
                for (int64_t k = lo[2]; k <= hi[2]; ++k) {
                    const auto it = cells_.find(key(i, j, k));
                    if (it == cells_.end()) continue;
                    for (uint32_t a = it->second.first; a < it->second.second; ++a) {
                        const Point& p = points_[a];
                        float d2 = 0, t = x.x - p.x;
                        d2 += t * t;
                        t = x.y - p.y;
                        d2 += t * t;
                        t = x.z - p.z;
                        d2 += t * t;
                        if (d2 < r2) f(p.index, d2);
                    }
                }
    }

  private:
    struct Point {
        float x, y, z;
        uint32_t index;  // into the points given to the constructor
    };
    int64_t cell(float v) const { return static_cast<int64_t>(std::floor(v * inverse_)); }
    // 21 bits per axis. Cells farther apart than 2^21 cells share a key: they are then
    // searched together, which costs time but not correctness (distances are tested).
    static uint64_t key(int64_t i, int64_t j, int64_t k) {
        constexpr uint64_t mask = (uint64_t{1} << 21) - 1;
        return (static_cast<uint64_t>(i) & mask) |
               ((static_cast<uint64_t>(j) & mask) << 21) |
               ((static_cast<uint64_t>(k) & mask) << 42);
    }

    float radius_ = 0, inverse_ = 0;
    std::vector<Point> points_;                                          // sorted by cell
    std::unordered_map<uint64_t, std::pair<uint32_t, uint32_t>> cells_;  // [begin, end)
};

}  // namespace apm
