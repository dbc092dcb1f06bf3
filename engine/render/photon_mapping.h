// The photon-mapping integrator of the paper, in both its modes: photons (step 1),
// the maps, the eye pass (step 2) with the indirect estimate the plan names, and
// the decision maps.
#pragma once

#include "engine/photon/photon_tracer.h"
#include "engine/render/decisions.h"
#include "engine/render/eye_pass.h"
#include "engine/render/indirect.h"
#include "engine/render/integrator.h"
#include "engine/render/parallel.h"

namespace apm {

class PhotonMappingIntegrator final : public Integrator {
  public:
    explicit PhotonMappingIntegrator(const RenderContext& context);
    RenderResult render_pass(const PassSpec& pass, const Progress& progress) override;

  private:
    RenderContext ctx_;
    PhotonTracer tracer_;
    EyePass eye_;
    std::unique_ptr<IndirectEstimate> indirect_;
    HostPool pool_;
    ReusedDecisions reused_;  // progressive.decisions: reuse
};

}  // namespace apm
