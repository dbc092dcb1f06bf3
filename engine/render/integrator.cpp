#include "engine/render/integrator.h"

#include "engine/render/photon_mapping.h"
#include "engine/render/reference.h"

namespace apm {

std::unique_ptr<Integrator> make_integrator(const RenderContext& context) {
    switch (context.plan.integrator) {
        case IntegratorKind::PhotonMapping:
            return std::make_unique<PhotonMappingIntegrator>(context);
        case IntegratorKind::Reference:
            return std::make_unique<ReferenceIntegrator>(context);
    }
    return nullptr;
}

}  // namespace apm
