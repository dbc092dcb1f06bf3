// The data access behind the inspector's "predicted vs actual classification" section.
#include "viewer/core/neighbour_classification.h"

namespace apm::viewer {

NeighbourClassification neighbour_classification(const RenderData& /*render*/, int /*x*/,
                                                 int /*y*/) {
    // No engine output carries per-neighbour predictions yet (docs/OUTPUTS.md).
    NeighbourClassification c;
    c.available = false;
    c.message = "not available in this build";
    return c;
}

}  // namespace apm::viewer
