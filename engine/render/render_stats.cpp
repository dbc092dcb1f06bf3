#include "engine/render/render_stats.h"

#include <filesystem>

#include "engine/render/resource_plan.h"

namespace apm {

void add_render_stats(nlohmann::json& st, const Scene& scene, const CompiledScene& cs,
                      const RenderPlan& plan, const DeviceInfo& device) {
    st["mode"] = to_string(plan.mode);
    st["device"] = device.description();
    // Two devices can share a name (POCL_DEVICES="pthread pthread"): the index tells them
    // apart.
    st["device_index"] = device.index;
    st["image"] = {{"width", plan.width}, {"height", plan.height}};
    Vec3 light_total;
    for (const auto& l : cs.lights) light_total = light_total + light_power(l);
    st["photons"]["light_power"] = {light_total.x, light_total.y, light_total.z};
    // Absolute, so that the stats name the scene from any folder (apm-viewer --inspect).
    std::error_code ec;
    std::filesystem::path abs = std::filesystem::weakly_canonical(scene.path, ec);
    if (ec) abs = std::filesystem::absolute(scene.path, ec);
    st["scene"] = {{"path", scene.path.empty() ? scene.path : abs.string()},
                   {"objects", scene.objects.size()},
                   {"primitives", cs.prims.size()},
                   {"bvh_nodes", cs.bvh.nodes.size()},
                   {"bvh_depth", cs.bvh.depth},
                   {"lights", cs.lights.size()}};
    st["settings"] = scene.settings;
    st["plan"] = plan.to_json();
    // The estimate, beside the measured peak RSS (tests/bench/memory_estimate.py).
    st["resources"] = estimate_resources(plan, scene).to_json();
}

}  // namespace apm
