// The scene's flat arrays as OpenCL buffers, uploaded once and shared by every kernel.
#pragma once

#include <vector>

#include "apm/abi.h"
#include "engine/cl/cl_context.h"

namespace apm {

struct DeviceScene {
    cl::Buffer nodes, prims, materials, lights, camera;
    int num_lights = 0;

    DeviceScene(const ClContext& cl, const std::vector<abi::BvhNode>& nodes,
                const std::vector<abi::Prim>& prims,
                const std::vector<abi::Material>& materials,
                const std::vector<abi::Light>& lights, const abi::Camera& camera)
        : nodes(upload(cl, nodes)),
          prims(upload(cl, prims)),
          materials(upload(cl, materials)),
          lights(upload(cl, lights)),
          camera(upload(cl, std::vector<abi::Camera>{camera})),
          num_lights(static_cast<int>(lights.size())) {}
};

inline cl::NDRange global_range(size_t n) {
    return cl::NDRange((n + kLocalSize - 1) / kLocalSize * kLocalSize);
}

}  // namespace apm
