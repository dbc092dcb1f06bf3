// The photon kd-tree (nanoflann over the photon records the map owns) and Jensen's
// k-nearest irradiance estimate with the normal check and the cone filter.
#include "engine/photon/photon_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <nanoflann.hpp>
#include <stdexcept>

namespace apm {

namespace {

// ---- nanoflann dataset adaptor (as nanoflann's examples/utils.h) ----
// Points are read straight from the records: no copy of the positions.
struct PhotonCloud {
    const std::vector<abi::Photon>* photons = nullptr;

    size_t kdtree_get_point_count() const { return photons->size(); }
    float kdtree_get_pt(uint32_t idx, int dim) const {
        const abi::Float3& p = (*photons)[idx].position;
        return dim == 0 ? p.x : (dim == 1 ? p.y : p.z);
    }
    template <class BBox>
    bool kdtree_get_bbox(BBox&) const {
        return false;  // let nanoflann compute it
    }
};

// uint32_t indices: the index array costs 4 bytes per photon instead of 8.
using Metric = nanoflann::L2_Simple_Adaptor<float, PhotonCloud, float, uint32_t>;
using Tree = nanoflann::KDTreeSingleIndexAdaptor<Metric, PhotonCloud, 3, uint32_t>;

// Leaf size 16: the node pool (32-byte nodes) costs ~6 bytes per photon instead of ~9
// with nanoflann's default 10, at the same query rate for k = 50-100 (measured on 1M
// photons on the faces of a box, scanline queries).
constexpr size_t kLeafMaxSize = 16;

// ---- Result set ----
// The k nearest photons within the radius cap whose stored normal agrees with the
// query normal, in nanoflann's result-set style. A max-heap on the squared distance:
// worstDist() is the cap until k are held, then the k-th distance, so the search
// never visits beyond the cap and shrinks as closer photons arrive. Photons whose
// normal disagrees are dropped in addPoint and do not count towards k.
class AgreeingKnnResult {
  public:
    using DistanceType = float;
    using IndexType = uint32_t;

    AgreeingKnnResult(size_t k, float radius2, const abi::Photon* photons,
                      const uint32_t* input, Vec3 n, uint32_t exclude,
                      std::vector<PhotonNeighbor>& heap)
        : k_(k),
          radius2_(radius2),
          photons_(photons),
          input_(input),
          n_(n),
          exclude_(exclude),
          heap_(heap) {
        init();
    }

    void init() {
        heap_.clear();
        heap_.reserve(std::min<size_t>(k_, 1024));
    }
    size_t size() const { return heap_.size(); }
    bool full() const { return heap_.size() == k_; }

    bool addPoint(float dist2, uint32_t index) {
        // nanoflann only offers points with dist2 < worstDist() as read at the start
        // of the leaf, so a full heap still needs the comparison.
        if (full() && !(dist2 < heap_.front().dist2)) return true;
        if ((exclude_ != kNoPhoton && input_[index] == exclude_) ||
            !photon_normal_agrees(photons_[index].normal_oct, n_))
            return true;
        if (full()) {
            std::pop_heap(heap_.begin(), heap_.end(), farther);
            heap_.back() = {index, dist2};
        } else {
            heap_.push_back({index, dist2});
        }
        std::push_heap(heap_.begin(), heap_.end(), farther);
        return true;  // keep searching
    }

    float worstDist() const { return full() ? heap_.front().dist2 : radius2_; }

  private:
    // A function object, not a function pointer, so that the heap inlines it.
    static constexpr auto farther = [](const PhotonNeighbor& a, const PhotonNeighbor& b) {
        return a.dist2 < b.dist2;  // max-heap: the farthest on top
    };

    size_t k_;
    float radius2_;
    const abi::Photon* photons_;  // stored order (the tree's leaves)
    const uint32_t* input_;       // per stored photon, its index as given
    Vec3 n_;
    uint32_t exclude_;
    std::vector<PhotonNeighbor>& heap_;
};

}  // namespace

struct PhotonMap::Impl {
    std::vector<abi::Photon> photons;  // in the tree's leaf order
    std::vector<uint32_t> input;       // per stored photon, its index as given
    PhotonCloud cloud;
    std::unique_ptr<Tree> tree;
    size_t tree_bytes = 0;  // index array + node pool, measured after the build

    explicit Impl(std::vector<abi::Photon> p) : photons(std::move(p)) {
        if (photons.size() > std::numeric_limits<uint32_t>::max())
            throw std::length_error("photon map: more than 2^32 - 1 photons");
        photons.shrink_to_fit();  // memory_bytes() counts what is held
        cloud.photons = &photons;
        if (photons.empty()) return;
        // The constructor builds the tree (nanoflann 1.4.3).
        tree = std::make_unique<Tree>(
            3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(kLeafMaxSize));
        // The photons stored in the order the tree's leaves index them, as Jensen's
        // balanced tree stores them, and the index array made the identity: a search
        // reads each leaf's photons from one run of memory instead of from anywhere in
        // the map. The tree visits the same nodes and offers the same distances in the
        // same order, so every estimate is unchanged bit for bit.
        std::vector<abi::Photon> ordered(photons.size());
        input.assign(tree->vAcc.begin(), tree->vAcc.end());
        for (uint32_t i = 0; i < input.size(); ++i) {
            ordered[i] = photons[input[i]];
            tree->vAcc[i] = i;
        }
        photons = std::move(ordered);
        tree_bytes = tree->usedMemory(*tree);
    }

    // Fills `heap` with the photons an estimate at (x, n) uses; returns false (and an
    // empty heap) when there is nothing to search.
    bool search(Vec3 x, Vec3 n, const EstimateSettings& s,
                std::vector<PhotonNeighbor>& heap, uint32_t exclude = kNoPhoton) const {
        heap.clear();
        const bool fixed = s.fixed_radius > 0.0f;
        const float radius = fixed ? s.fixed_radius : s.max_radius;
        if (!tree || (s.k <= 0 && !fixed) || !(radius > 0.0f)) return false;
        const float radius2 = radius * radius;
        // Without a cap the heap never fills, so worstDist() stays the radius.
        const size_t k =
            fixed ? std::numeric_limits<size_t>::max() : static_cast<size_t>(s.k);
        AgreeingKnnResult result(k, radius2, photons.data(), input.data(), n, exclude,
                                 heap);
        const float query[3] = {x.x, x.y, x.z};
        tree->findNeighbors(result, query, nanoflann::SearchParams());
        return true;
    }
};

PhotonMap::PhotonMap() = default;
PhotonMap::PhotonMap(std::vector<abi::Photon> photons)
    : impl_(std::make_unique<Impl>(std::move(photons))) {}
PhotonMap::~PhotonMap() = default;
PhotonMap::PhotonMap(PhotonMap&&) noexcept = default;
PhotonMap& PhotonMap::operator=(PhotonMap&&) noexcept = default;

std::vector<PhotonNeighbor> PhotonMap::gather(Vec3 x, Vec3 n,
                                              const EstimateSettings& settings) const {
    std::vector<PhotonNeighbor> found;
    gather(x, n, settings, found);
    return found;
}

void PhotonMap::gather(Vec3 x, Vec3 n, const EstimateSettings& settings,
                       std::vector<PhotonNeighbor>& found) const {
    found.clear();
    if (!impl_) return;
    impl_->search(x, n, settings, found);
    for (PhotonNeighbor& f : found) f.index = impl_->input[f.index];
}

Vec3 PhotonMap::irradiance(Vec3 x, Vec3 n, const EstimateSettings& settings,
                           uint32_t exclude) const {
    if (!impl_) return Vec3(0.0f);
    // Per-thread scratch: no allocation per query, no state shared between threads.
    thread_local std::vector<PhotonNeighbor> found;
    if (!impl_->search(x, n, settings, found, exclude) || found.empty())
        return Vec3(0.0f);

    const bool fixed = settings.fixed_radius > 0.0f;
    const float max_r = fixed ? settings.fixed_radius : settings.max_radius;
    const float max_r2 = max_r * max_r;
    // r: the k-th (farthest) photon's distance when k were found, else the cap. The
    // heap's top is the farthest. Floor it so k photons at the query point itself
    // give a large finite value, not inf.
    float r2 = !fixed && found.size() == static_cast<size_t>(settings.k)
                   ? found.front().dist2
                   : max_r2;
    r2 = std::max(r2, 1e-12f * max_r2);

    const std::vector<abi::Photon>& ph = impl_->photons;
    Vec3 sum(0.0f);
    if (settings.filter == PhotonFilter::Cone) {
        // Jensen's cone filter (Realistic Image Synthesis Using Photon Mapping, 2001,
        // "Filtering"): w_p = 1 - d_p / (k r), normalised by
        // (1 - 2 / (3 k)) so that a uniform density is estimated without bias.
        const float ck = settings.cone_k;
        const float inv_kr = 1.0f / (ck * std::sqrt(r2));
        for (const PhotonNeighbor& f : found) {
            const abi::Float3& p = ph[f.index].power;
            float w = 1.0f - std::sqrt(f.dist2) * inv_kr;
            sum = sum + Vec3(p.x, p.y, p.z) * w;
        }
        return sum / ((1.0f - 2.0f / (3.0f * ck)) * APM_PI * r2);
    }
    for (const PhotonNeighbor& f : found) {
        const abi::Float3& p = ph[f.index].power;
        sum = sum + Vec3(p.x, p.y, p.z);
    }
    return sum / (APM_PI * r2);
}

float PhotonMap::mean_knn_radius(const EstimateSettings& settings, size_t samples) const {
    if (!impl_ || impl_->photons.empty() || samples == 0) return 0.0f;
    EstimateSettings knn = settings;
    knn.fixed_radius = 0;
    std::vector<PhotonNeighbor> found;
    double sum = 0;
    size_t count = 0;
    for (const abi::Photon& photon :
         every(std::max<size_t>(1, impl_->photons.size() / samples))) {
        ++count;
        const abi::Float3& p = photon.position;
        impl_->search(Vec3(p.x, p.y, p.z), decode_oct(photon.normal_oct), knn, found);
        sum += found.size() == static_cast<size_t>(knn.k) ? std::sqrt(found.front().dist2)
                                                          : knn.max_radius;
    }
    return static_cast<float>(sum / static_cast<double>(count));
}

EstimateSettings PhotonMap::resolve(EstimateSettings settings) const {
    if (settings.fixed_radius == kAutoRadius) {
        const float r = mean_knn_radius(settings);
        settings.fixed_radius = r > 0.0f ? r : settings.max_radius;
    }
    return settings;
}

size_t PhotonMap::size() const { return impl_ ? impl_->photons.size() : 0; }

std::vector<abi::Photon> PhotonMap::every(size_t step,
                                          std::vector<uint32_t>* order) const {
    const size_t n = size();
    std::vector<abi::Photon> out(step ? (n + step - 1) / step : 0);
    if (order) order->clear();
    for (size_t i = 0; i < n && !out.empty(); ++i) {
        const uint32_t given = impl_->input[i];
        if (given % step != 0) continue;
        out[given / step] = impl_->photons[i];
        if (order) order->push_back(given / step);
    }
    return out;
}

size_t PhotonMap::memory_bytes() const {
    if (!impl_) return 0;
    return impl_->photons.capacity() * sizeof(abi::Photon) +
           impl_->input.capacity() * sizeof(uint32_t) + impl_->tree_bytes;
}

// ---- Octahedral normal encoding (apm/shared_math.h, as the kernels encode it) ----

uint32_t encode_oct(Vec3 n) { return abi::Oct_EncodeXyz(n.x, n.y, n.z); }

Vec3 decode_oct(uint32_t code) {
    const abi::Float3 v = abi::Oct_DecodeUnnormalized(code);
    return normalize(Vec3(v.x, v.y, v.z));
}

}  // namespace apm
