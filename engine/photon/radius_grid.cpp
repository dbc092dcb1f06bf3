#include "engine/photon/radius_grid.h"

namespace apm {

RadiusGrid::RadiusGrid(const std::vector<abi::Photon>& points, float radius) {
    if (points.empty() || !(radius > 0) || !std::isfinite(radius)) return;
    float lo[3], hi[3];
    for (int a = 0; a < 3; ++a) lo[a] = hi[a] = (&points[0].position.x)[a];
    for (const abi::Photon& p : points)
        for (int a = 0; a < 3; ++a) {
            const float v = (&p.position.x)[a];
            if (!std::isfinite(v)) return;
            lo[a] = std::min(lo[a], v);
            hi[a] = std::max(hi[a], v);
        }
    const double limit = std::max(4.0 * static_cast<double>(points.size()), 1048576.0);
    double cells = 1;
    for (int a = 0; a < 3; ++a) {
        const double n = std::floor((double(hi[a]) - lo[a]) / radius) + 1;
        cells *= n;
        if (cells > limit) return;
        dims_[a] = static_cast<int>(n);
        origin_[a] = lo[a];
    }
    radius_ = radius;
    inverse_ = 1.0f / radius;
    // Counting sort by cell (x fastest), points in their given order within a cell.
    std::vector<uint32_t> of(points.size());
    start_.assign(static_cast<size_t>(cells) + 1, 0);
    for (size_t i = 0; i < points.size(); ++i) {
        const abi::Float3& p = points[i].position;
        const int c[3] = {std::clamp(cell(p.x, 0), 0, dims_[0] - 1),
                          std::clamp(cell(p.y, 1), 0, dims_[1] - 1),
                          std::clamp(cell(p.z, 2), 0, dims_[2] - 1)};
        of[i] = static_cast<uint32_t>(
            (static_cast<size_t>(c[2]) * dims_[1] + c[1]) * dims_[0] + c[0]);
        ++start_[of[i] + 1];
    }
    for (size_t c = 1; c < start_.size(); ++c) {
        occupied_ += start_[c] > 0;
        start_[c] += start_[c - 1];
    }
    points_.resize(points.size());
    std::vector<uint32_t> next(start_.begin(), start_.end() - 1);
    for (size_t i = 0; i < points.size(); ++i) {
        const abi::Float3& p = points[i].position;
        points_[next[of[i]]++] = {p.x, p.y, p.z, static_cast<uint32_t>(i)};
    }
}

}  // namespace apm
