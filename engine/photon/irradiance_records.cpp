#include "engine/photon/irradiance_records.h"

#include <algorithm>
#include <cmath>

namespace apm {

namespace {
// A function object, not a function pointer, so that the sorts inline the comparison.
constexpr auto nearer = [](const PhotonNeighbor& a, const PhotonNeighbor& b) {
    return a.dist2 < b.dist2;
};
}  // namespace

void IrradianceRecords::build(std::vector<abi::Photon> records,
                              const EstimateSettings& settings) {
    search_ = settings;
    search_.k = kCandidates;
    search_.max_radius = 2.0f * settings.max_radius;
    smooth_ = settings;
    smooth_.k = kSmoothCandidates;
    // The smooth field's search has one radius, the grid's (lookups use it too), unless
    // a cell would hold so many records that the kd-tree is faster.
    grid_ = RadiusGrid(
        records, smooth_.fixed_radius > 0 ? smooth_.fixed_radius : smooth_.max_radius);
    if (grid_.mean_occupancy() > kGridMaxOccupancy) grid_ = RadiusGrid();
    slots_.resize(records.size());
    slot_.resize(records.size());
    for (uint32_t s = 0; s < records.size(); ++s) {
        const uint32_t i = grid_.empty() ? s : grid_.index(s);
        const abi::Photon& r = records[i];
        const abi::Float3 v = abi::Oct_DecodeUnnormalized(r.normal_oct);
        Slot& slot = slots_[s];
        slot.v = Vec3(v.x, v.y, v.z);
        slot.vv = dot(slot.v, slot.v);
        slot.n = decode_oct(r.normal_oct);
        slot.position = Vec3(r.position.x, r.position.y, r.position.z);
        slot.e = Vec3(r.power.x, r.power.y, r.power.z);
        slot_[i] = s;
    }
    records_ = PhotonMap(std::move(records));
}

std::vector<abi::Photon> IrradianceRecords::records() const { return records_.every(1); }

void IrradianceRecords::grid_agreeing(Vec3 x, Vec3 n, size_t cap,
                                      std::vector<PhotonNeighbor>& found) const {
    // Every point of a row is written and kept or overwritten by the next: no branch on
    // the distance and normal tests, whose outcome a branch predictor cannot guess.
    const float r2 = grid_.radius2();
    size_t count = 0;
    grid_.rows(x, [&](uint32_t begin, uint32_t end) {
        if (found.size() < count + (end - begin)) found.resize(count + (end - begin));
        for (uint32_t s = begin; s < end; ++s) {
            const float d2 = grid_.dist2(x, s);
            const Slot& r = slots_[s];
            found[count] = {s, d2};
            count += (d2 < r2) & photon_normal_agrees(r.v, r.vv, n);
        }
    });
    found.resize(count);
    if (found.size() > cap) {
        std::nth_element(found.begin(), found.begin() + (cap - 1), found.end(), nearer);
        found.resize(cap);
    }
}

void IrradianceRecords::tree_gather(Vec3 x, Vec3 n, const EstimateSettings& search,
                                    std::vector<PhotonNeighbor>& found) const {
    records_.gather(x, n, search, found);
    for (PhotonNeighbor& f : found) f.index = slot_[f.index];
}

const std::vector<PhotonNeighbor>& IrradianceRecords::smooth_candidates(Vec3 x,
                                                                        Vec3 n) const {
    if (grid_.empty()) return agreeing(x, n, smooth_);
    // What the kd-tree's search returns: the k nearest agreeing records within the
    // radius (all of them with a fixed radius), then those within kNormalAgree, in the
    // scan's order (the field's sums are the same in any order but for rounding).
    thread_local std::vector<PhotonNeighbor> found;
    grid_agreeing(
        x, n,
        smooth_.fixed_radius > 0 ? found.max_size() : static_cast<size_t>(smooth_.k),
        found);
    std::erase_if(found, [&](const PhotonNeighbor& f) {
        return !(dot(slots_[f.index].n, n) > kNormalAgree);
    });
    return found;
}

const std::vector<PhotonNeighbor>& IrradianceRecords::agreeing(
    Vec3 x, Vec3 n, const EstimateSettings& search) const {
    thread_local std::vector<PhotonNeighbor> found;
    tree_gather(x, n, search, found);
    std::erase_if(found, [&](const PhotonNeighbor& f) {
        return !(dot(slots_[f.index].n, n) > kNormalAgree);
    });
    std::sort(found.begin(), found.end(), nearer);
    return found;
}

bool IrradianceRecords::lookup(Vec3 x, Vec3 n, Vec3& irradiance) const {
    thread_local std::vector<PhotonNeighbor> found;
    const size_t k = static_cast<size_t>(search_.k);
    // The nearest record within kNormalAgree in `found`, the first of equals (as the
    // search's order gives them), and whether another ties with it.
    const auto nearest_agreeing = [&](bool& tie) {
        const PhotonNeighbor* best = nullptr;
        tie = false;
        for (const PhotonNeighbor& f : found)
            if (dot(slots_[f.index].n, n) > kNormalAgree) {
                if (!best || f.dist2 < best->dist2) {
                    best = &f;
                    tie = false;
                } else if (f.dist2 == best->dist2) {
                    tie = true;
                }
            }
        return best;
    };
    bool tie = false;
    const PhotonNeighbor* best = nullptr;
    if (!grid_.empty() && !(search_.fixed_radius > 0)) {
        // The grid holds the agreeing records within h = max_radius, half the lookup's
        // radius. The answer is the nearest within kNormalAgree among the k nearest
        // agreeing: where that record b is unique and at most k lie as near as it, it is
        // among them, whether k lie within h or not (fewer than k within h: the k
        // nearest within 2 h hold them all, and every record beyond h is farther than
        // b). Else the k nearest are taken as the kd-tree takes them.
        grid_agreeing(x, n, found.max_size(), found);
        best = nearest_agreeing(tie);
        if (best && !tie) {
            size_t as_near = 0;
            for (const PhotonNeighbor& f : found) as_near += f.dist2 <= best->dist2;
            if (as_near <= k) {
                irradiance = slots_[best->index].e;
                return true;
            }
        }
        if (found.size() >= k) {
            if (!best) return false;  // none within kNormalAgree among the k nearest
            std::nth_element(found.begin(), found.begin() + (k - 1), found.end(), nearer);
            found.resize(k);
            best = nearest_agreeing(tie);
            if (!best) return false;
            irradiance = slots_[best->index].e;
            return true;
        }
    }
    tree_gather(x, n, search_, found);
    best = nearest_agreeing(tie);
    if (!best) return false;
    irradiance = slots_[best->index].e;
    return true;
}

bool IrradianceRecords::smooth(Vec3 x, Vec3 n, Vec3& irradiance, Vec3 grad[3]) const {
    const std::vector<PhotonNeighbor>& found = smooth_candidates(x, n);
    // E = sum w_i E_i / sum w_i, w_i = (1 - d_i^2 / h^2)^2:
    // dE/dx = sum dw_i/dx (E_i - E) / sum w_i, dw_i/dx = -4 (1 - d_i^2/h^2) (x - x_i) /
    // h^2.
    const float inv_h2 = 1.0f / (smooth_.max_radius * smooth_.max_radius);
    float wsum = 0;
    Vec3 esum(0.0f);
    for (const PhotonNeighbor& f : found) {
        const float u = std::max(0.0f, 1.0f - f.dist2 * inv_h2);
        wsum += u * u;
        esum = esum + slots_[f.index].e * (u * u);
    }
    if (!(wsum > 0.0f)) return false;
    irradiance = esum / wsum;
    grad[0] = grad[1] = grad[2] = Vec3(0.0f);
    for (const PhotonNeighbor& f : found) {
        const Slot& r = slots_[f.index];
        const float u = std::max(0.0f, 1.0f - f.dist2 * inv_h2);
        const Vec3 d = x - r.position;
        const Vec3 de = (r.e - irradiance) * (-4.0f * u * inv_h2 / wsum);
        grad[0] = grad[0] + de * d.x;
        grad[1] = grad[1] + de * d.y;
        grad[2] = grad[2] + de * d.z;
    }
    return true;
}

}  // namespace apm
