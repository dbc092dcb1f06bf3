// The compile stage: the one place where the host scene becomes the flat kernel
// arrays of kernels_cl/include/apm/abi.h (kernels never see C++ types).
#pragma once

#include <vector>

#include "apm/abi.h"
#include "engine/accel/bvh_builder.h"
#include "engine/profile/profile.h"
#include "engine/scene/scene.h"

namespace apm {

struct CompiledScene {
    std::vector<abi::Prim> prims;  // in BVH leaf order
    FlatBvh bvh;
    std::vector<abi::Material>
        materials;                   // scene materials, then one emitter per area light
    std::vector<abi::Light> lights;  // area lights, then point lights
    std::vector<abi::CausticTarget>
        caustic_targets;  // bounding spheres of specular objects
    abi::Camera camera{};
    double bvh_seconds = 0;
};

// `profile`: where the bvh stage's span goes when profiling (ClContext::profile).
CompiledScene compile_scene(const Scene& scene, Profile* profile = nullptr);

// Total emitted power of a light (W, RGB): pi * A * L for area lights, 4 pi * I for
// points.
Vec3 light_power(const abi::Light& light);

}  // namespace apm
