// indirect: direct — Jensen's density estimate over the global photons that carry
// indirect light, read at the shading point (the paper's estimate, kept by Table 1).
#include <stdexcept>

#include "engine/photon/photon_map.h"
#include "engine/render/indirect.h"
#include "engine/render/parallel.h"

namespace apm {

namespace {

class PhotonMapIndirect final : public IndirectEstimate {
  public:
    // Only photons with at least one diffuse bounce behind them: first hits are the
    // direct light, and specular-only paths are the caustic map's, both counted apart.
    void prepare(const PhotonTraceResult& photons, const EstimateSettings& settings,
                 uint32_t, HostPool&) override {
        std::vector<abi::Photon> indirect;
        for (const auto& p : photons.global)
            if (p.info & APM_PHOTON_DIFFUSE_BEFORE) indirect.push_back(p);
        map_ = PhotonMap(std::move(indirect));
        settings_ = map_.resolve(settings);
    }
    const EstimateSettings& settings() const override { return settings_; }

    void irradiance(const TileResult& tr, std::vector<Vec3>& out,
                    HostPool& pool) const override {
        out.resize(tr.hits.size());
        pool.ranges(tr.num_pixels, [&](int b, int e) {
            for (int s = tr.sample_offset[b]; s < tr.sample_offset[e]; ++s) {
                const size_t sample = static_cast<size_t>(s);
                for (int h = 0; h < tr.hit_counts[sample]; ++h) {
                    const size_t slot = sample * tr.max_hits + h;
                    const abi::HitRecord& r = tr.hits[slot];
                    out[slot] = map_.irradiance(
                        Vec3(r.position.x, r.position.y, r.position.z),
                        Vec3(r.normal.x, r.normal.y, r.normal.z), settings_);
                }
            }
        });
    }

    nlohmann::json stats() const override { return {{"indirect_used", map_.size()}}; }
    size_t memory_bytes() const override { return map_.memory_bytes(); }

  private:
    EstimateSettings settings_;
    PhotonMap map_;
};

}  // namespace

std::unique_ptr<IndirectEstimate> make_indirect_estimate(const RenderContext& context) {
    switch (context.plan.indirect) {
        case IndirectEstimator::Direct:
            return std::make_unique<PhotonMapIndirect>();
        case IndirectEstimator::FinalGather:
            return make_final_gather(context);
        case IndirectEstimator::Auto:
            break;  // make_plan resolves it
    }
    throw std::logic_error("make_indirect_estimate: an unresolved indirect estimator");
}

}  // namespace apm
