// The decisions stage: the per-pixel maps of what the adaptive method refined
// (refine.shade / shadow / highlight) and where photons landed (photons.density); and
// the decisions a progressive render keeps from pass 1 (progressive.decisions: reuse).
#pragma once

#include <vector>

#include "apm/abi.h"
#include "engine/output/frame.h"
#include "engine/photon/photon_tracer.h"
#include "engine/render/eye_pass.h"

namespace apm {

// Pass 1's refinement decisions, replayed by every later pass (docs/METHOD.md,
// "Progressive passes"): the photon cells as refined and each pixel's AA sub-sample
// side. The photons stage (photons.h) and the eye pass (eye_pass.h) record them while
// `recorded` is false and replay them once it is true.
struct ReusedDecisions {
    EmissionLayout emission;
    std::vector<int> aa_side;  // per pixel: n (supersampled) or 1
    bool recorded = false;
};

// Fills the refine.shade/shadow/highlight layers: the fraction of each pixel's shading
// points that were light-oversampled for each reason. Conventional sampling has no
// reason: all three hold the oversampled fraction there. Returns the pixels with at
// least one oversampled shading point.
long long light_decision_maps(const RenderPlan& plan, const ShadingCounts& counts,
                              Frame& frame);

// Adds to `density` the stored photons that project into each pixel (ignoring
// occlusion): an overlay of where photons were spent.
void photon_density(const abi::Camera& camera, const std::vector<abi::Photon>& photons,
                    std::vector<float>& density);

}  // namespace apm
