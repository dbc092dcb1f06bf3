// Precomputed irradiance (Christensen 1999, "Faster photon map global illumination"):
// the global map's irradiance estimate made once at a subset of its photons and stored
// with each photon's normal, so that a final-gather ray reads one nearby record instead
// of searching k photons (docs/METHOD.md §9).
#pragma once

#include <cstddef>
#include <vector>

#include "engine/photon/photon_map.h"
#include "engine/photon/radius_grid.h"

namespace apm {

class IrradianceRecords {
  public:
    // A record agrees with a query normal when dot(n_record, n) exceeds this.
    static constexpr float kNormalAgree = 0.9f;
    // Records searched for one that agrees, nearest first.
    static constexpr int kCandidates = 8;

    IrradianceRecords() = default;
    // Records at photons 0, stride, 2 stride, ... of `map`; `ranges(n, f)` runs
    // f(begin, end) over [0, n) (in parallel or not). Lookups search within
    // 2 * settings.max_radius.
    template <class Ranges>
    IrradianceRecords(const PhotonMap& map, int stride, const EstimateSettings& settings,
                      Ranges&& ranges);

    // The irradiance of the nearest record to x whose normal agrees with n (among the
    // kCandidates nearest), else false.
    bool lookup(Vec3 x, Vec3 n, Vec3& irradiance) const;
    // Records the smooth field weighs at most (all within photons.max_radius, where
    // records are as dense as k photons / record_stride: the field stays continuous).
    static constexpr int kSmoothCandidates = 64;
    // The smooth field of the irradiance cache: the agreeing records within
    // h = photons.max_radius, weighted by (1 - d^2/h^2)^2 (zero at h, so a record that
    // enters or leaves the search makes no jump), and its gradient: grad[a] = dE/dx_a
    // (RGB). False where none agrees.
    bool smooth(Vec3 x, Vec3 n, Vec3& irradiance, Vec3 grad[3]) const;

    size_t size() const { return records_.size(); }
    size_t memory_bytes() const {
        return records_.memory_bytes() + grid_.memory_bytes() +
               slots_.capacity() * sizeof(Slot) + slot_.capacity() * sizeof(uint32_t);
    }
    // The records as photons: position, the photon's normal, power = irradiance (W/m^2).
    std::vector<abi::Photon> records() const;

  private:
    // A record as the searches read it, decoded once and stored in the grid's cell
    // order (a slot), so that a query reads its cells' records contiguously.
    struct Slot {
        Vec3 v;    // the stored normal, decoded but not normalised (the map's test)
        float vv;  // dot(v, v)
        Vec3 n;    // the unit normal (kNormalAgree)
        Vec3 position, e;
    };
    // The agreeing records near (x, n) from the kd-tree, as slots, nearest first.
    const std::vector<PhotonNeighbor>& agreeing(Vec3 x, Vec3 n,
                                                const EstimateSettings& search) const;
    // The kd-tree's records near (x, n) as slots, in its order.
    void tree_gather(Vec3 x, Vec3 n, const EstimateSettings& search,
                     std::vector<PhotonNeighbor>& found) const;
    // The agreeing records (the map's normal test) within the grid's radius, at most
    // the `cap` nearest, as slots, in no order.
    void grid_agreeing(Vec3 x, Vec3 n, size_t cap,
                       std::vector<PhotonNeighbor>& found) const;
    // smooth()'s records: agreeing() with the smooth settings, from the grid, in its
    // scan's order.
    const std::vector<PhotonNeighbor>& smooth_candidates(Vec3 x, Vec3 n) const;
    void build(std::vector<abi::Photon> records, const EstimateSettings& settings);
    // Records per grid cell above which smooth() and lookup() search the kd-tree.
    static constexpr double kGridMaxOccupancy = 512;
    PhotonMap records_;
    RadiusGrid grid_;             // the smooth field's fixed-radius search
    std::vector<Slot> slots_;     // the records in the grid's order (else the map's)
    std::vector<uint32_t> slot_;  // per record index, its slot
    EstimateSettings search_, smooth_;
};

template <class Ranges>
IrradianceRecords::IrradianceRecords(const PhotonMap& map, int stride,
                                     const EstimateSettings& settings, Ranges&& ranges) {
    const size_t step = static_cast<size_t>(stride);
    // The estimates in the map's stored order (neighbours one after another, so that
    // consecutive searches read the same nodes); each is independent of the order.
    std::vector<uint32_t> order;
    std::vector<abi::Photon> records = map.every(step, &order);
    ranges(static_cast<int>(records.size()), [&](int b, int e) {
        for (int o = b; o < e; ++o) {
            const uint32_t i = order[static_cast<size_t>(o)];
            const size_t at = static_cast<size_t>(i) * step;
            abi::Photon r = records[static_cast<size_t>(i)];
            const abi::Float3& x = r.position;
            // A fixed-radius estimate (a progressive pass) leaves out the photon the
            // record sits on: counted, it adds its own flux over the disc, a bias that
            // grows as the radius shrinks. The k-nearest estimate keeps it, as
            // Christensen's does.
            const uint32_t self =
                settings.fixed_radius > 0 ? static_cast<uint32_t>(at) : kNoPhoton;
            Vec3 irradiance = map.irradiance(Vec3(x.x, x.y, x.z),
                                             decode_oct(r.normal_oct), settings, self);
            r.power = {irradiance.x, irradiance.y, irradiance.z};
            records[static_cast<size_t>(i)] = r;
        }
    });
    build(std::move(records), settings);
}

}  // namespace apm
