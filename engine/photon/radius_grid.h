// A uniform grid for fixed-radius neighbour queries over photon records: the irradiance
// cache's smooth field asks for every record within one fixed radius h, about 24 at a
// time, 10^6 times a render. A dense grid of cell h with its points sorted by cell
// answers that from at most 3 x 3 contiguous runs of points (each row of up to 3 cells
// along x is one run), several times faster than the k-nearest kd-tree search on the
// same points (docs/PERFORMANCE.md).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "apm/abi.h"
#include "engine/scene/vec3.h"

namespace apm {

class RadiusGrid {
  public:
    RadiusGrid() = default;
    // The grid over `points`' positions, for queries of radius `radius`. Empty (every
    // query finds nothing; use a kd-tree instead) when the radius is not positive and
    // finite, or the grid would need more than max(4 points, 2^20) cells (a radius far
    // below the points' extent).
    RadiusGrid(const std::vector<abi::Photon>& points, float radius);

    bool empty() const { return points_.empty(); }
    // Points per non-empty cell: where it is large (a radius near the scene's size) a
    // query scans most of the points and a kd-tree is the better search.
    double mean_occupancy() const {
        return occupied_ ? static_cast<double>(points_.size()) / occupied_ : 0.0;
    }
    size_t memory_bytes() const {
        return points_.capacity() * sizeof(Point) + start_.capacity() * sizeof(uint32_t);
    }

    // The runs of slots [begin, end) a query at x tests: f(begin, end) per row of cells
    // the ball's box touches. A slot is a point's place in the grid's cell order
    // (index(slot) gives the constructor's index): data a caller keeps in that order is
    // read contiguously, and tested without a branch per point.
    template <class F>
    void rows(Vec3 x, F&& f) const {
        if (points_.empty()) return;
        // The cells of the ball's box, padded so that rounding in x -/+ r cannot lose a
        // point that the distance test keeps.
        const float pad = radius_ * (1.0f + 1e-5f);
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::max(0, cell(x[a] - pad, a));
            hi[a] = std::min(dims_[a] - 1, cell(x[a] + pad, a));
            if (lo[a] > hi[a]) return;
        }
        for (int k = lo[2]; k <= hi[2]; ++k)
            for (int j = lo[1]; j <= hi[1]; ++j) {
                const size_t row = (static_cast<size_t>(k) * dims_[1] + j) * dims_[0];
                const uint32_t begin = start_[row + lo[0]], end = start_[row + hi[0] + 1];
                if (begin < end) f(begin, end);
            }
    }
    // The squared distance from x to the point in `slot`, summed over x, y, z in that
    // order as nanoflann's L2 metric sums it, so that it equals the kd-tree's bit for
    // bit; and the radius squared it is compared with.
    float dist2(Vec3 x, uint32_t slot) const {
        const Point& p = points_[slot];
        float d2 = 0, t = x.x - p.x;
        d2 += t * t;
        t = x.y - p.y;
        d2 += t * t;
        t = x.z - p.z;
        d2 += t * t;
        return d2;
    }
    float radius2() const { return radius_ * radius_; }
    // Calls f(index, dist2) for every point with dist2 < radius^2 of x, with the
    // constructor's index, in no particular order (what rows() and dist2() give a
    // caller that keeps its data in the grid's order).
    template <class F>
    void query(Vec3 x, F&& f) const {
        const float r2 = radius2();
        rows(x, [&](uint32_t begin, uint32_t end) {
            for (uint32_t slot = begin; slot < end; ++slot) {
                const float d2 = dist2(x, slot);
                if (d2 < r2) f(points_[slot].index, d2);
            }
        });
    }
    // The constructor's index of the point in `slot`.
    uint32_t index(uint32_t slot) const { return points_[slot].index; }

  private:
    struct Point {
        float x, y, z;
        uint32_t index;  // into the points given to the constructor
    };
    // The cell of coordinate v along axis a, unclamped (a query's ball may leave the
    // grid; the caller clamps).
    int cell(float v, int a) const {
        // A NaN (a query at an undefined point) maps below the grid: no cells.
        const float c = std::floor((v - origin_[a]) * inverse_);
        return !(c >= -1.0f) ? -1
                             : (c > float(dims_[a]) ? dims_[a] : static_cast<int>(c));
    }

    float radius_ = 0, inverse_ = 0;
    float origin_[3] = {0, 0, 0};
    int dims_[3] = {0, 0, 0};
    size_t occupied_ = 0;
    std::vector<Point> points_;    // sorted by cell, x fastest
    std::vector<uint32_t> start_;  // per cell, its first point; one past the last cell
};

}  // namespace apm
