#include "engine/render/photon_mapping.h"

#include "engine/render/decisions.h"
#include "engine/render/maps.h"
#include "engine/render/photons.h"

namespace apm {

namespace {

nlohmann::json vec_json(Vec3 v) { return {v.x, v.y, v.z}; }

nlohmann::json map_json(const MapStats& m) {
    return {{"emitted", m.emitted},
            {"stored", m.stored},
            {"refined_cells", m.refined_cells},
            {"refined_for_spread", m.refined_for_spread},
            {"cap_reached", m.cap_reached},
            {"budget_reached", m.budget_reached},
            {"stopped_cells", m.stopped_cells}};
}

}  // namespace

PhotonMappingIntegrator::PhotonMappingIntegrator(const RenderContext& c)
    : ctx_(c),
      tracer_(c.cl, c.device, c.scene.lights, c.scene.caustic_targets,
              c.plan.kernel_options),
      eye_(c.cl, c.device, c.plan),
      indirect_(make_indirect_estimate(c)),
      pool_(c.plan.threads) {}

RenderResult PhotonMappingIntegrator::render_pass(const PassSpec& pass,
                                                  const Progress& progress) {
    const RenderPlan& plan = ctx_.plan;
    // Reused decisions: pass 1 records them, every later pass replays them.
    ReusedDecisions* reused = nullptr;
    if (plan.progressive.decisions == PassDecisions::Reuse) {
        if (pass.index == 1) reused_ = {};
        reused = &reused_;
    }
    PhotonTraceResult photons = trace_photons(tracer_, plan, pass.seed, progress, reused);
    if (progress) progress(-1, "kd-trees");
    EstimateSettings caustic = plan.estimate, global = plan.estimate;
    caustic.fixed_radius = pass.caustic_radius;
    global.fixed_radius = pass.global_radius;
    PhotonMaps maps = build_maps(photons, caustic, global, pass.seed, *indirect_, pool_,
                                 ctx_.cl.profile());

    RenderResult result;
    Frame& fr = result.frame;
    fr.resize(plan.width, plan.height);
    eye_.set_seed(pass.seed);
    EyePassResult eye =
        run_eye_pass(eye_, plan, ctx_.scene.materials, maps.caustic,
                     maps.caustic_estimate, *indirect_, pool_, fr, progress, reused);
    if (reused) reused->recorded = true;

    indirect_->write_layers(fr);
    const long long light_oversampled = light_decision_maps(plan, eye.counts, fr);
    photon_density(ctx_.scene.camera, photons.caustic, fr.photon_density);
    photon_density(ctx_.scene.camera, photons.global, fr.photon_density);

    nlohmann::json& st = result.stats;
    st["photons"] = {{"caustic", map_json(photons.caustic_stats)},
                     {"global", map_json(photons.global_stats)}};
    st["photons"]["global"]["emitted_power"] =
        vec_json(photons.global_stats.emitted_power);
    st["photons"].update(indirect_->stats());
    st["photons"]["map_bytes"] = maps.caustic.memory_bytes() + indirect_->memory_bytes();
    st["pixels"] = {{"total", plan.width * plan.height},
                    {"light_oversampled", light_oversampled},
                    {"aa_supersampled", eye.aa_supersampled}};
    st["rays"] = {{"eye", eye.eye_rays},
                  {"shadow", eye.shadow_rays},
                  {"photon", photons.global_stats.rays + photons.caustic_stats.rays}};
    st["time_s"] = {{"photon_trace", photons.seconds},
                    {"kdtree", maps.seconds},
                    {"eye_pass", eye.seconds},
                    // Of which: the eye and direct-light kernels; the rest is gathers.
                    {"eye_kernels", eye.kernel_seconds},
                    {"gathers", eye.seconds - eye.kernel_seconds}};
    st.merge_patch(indirect_->pass_stats());
    result.caustic_radius = maps.caustic_estimate.fixed_radius;
    result.global_radius = indirect_->settings().fixed_radius;
    result.caustic_photons = std::move(photons.caustic);
    result.global_photons = std::move(photons.global);
    return result;
}

}  // namespace apm
