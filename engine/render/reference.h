// The reference integrator (reference mode, docs/METHOD.md "The reference path
// tracer"): an unbiased path tracer, kernels_cl/path_trace.cl, on the same compiled
// scene as the photon mapper, tile by tile. It fills the beauty and variance layers
// only; the photon-mapping layers stay zero.
#pragma once

#include "engine/render/integrator.h"

namespace apm {

class ReferenceIntegrator final : public Integrator {
  public:
    explicit ReferenceIntegrator(const RenderContext& context);
    RenderResult render_pass(const PassSpec& pass, const Progress& progress) override;

  private:
    RenderContext ctx_;
    cl::Kernel trace_;
};

}  // namespace apm
