// Builds the BVH on the host with Embree's generic builder (rtcBuildBVH, our own node
// and leaf callbacks) and flattens it into the depth-first node array the kernels
// traverse (kernels_cl/include/apm/bvh.h).
#pragma once

#include <cstdint>
#include <vector>

#include "apm/abi.h"

namespace apm {

struct FlatBvh {
    std::vector<abi::BvhNode> nodes;
    // Leaf order: kernel primitive i is input primitive order[i].
    std::vector<uint32_t> order;
    int depth = 0;  // longest root-to-leaf path (the kernel's stack holds 64)
};

struct BvhSettings {
    int max_leaf_size = 4;
    int max_depth = 48;  // below the kernel's traversal stack of 64
};

// Axis-aligned bounds of a primitive (spheres: centre +- radius).
void prim_bounds(const abi::Prim& p, float lo[3], float hi[3]);

// Throws std::runtime_error on an Embree failure or an empty primitive list.
FlatBvh build_bvh(const std::vector<abi::Prim>& prims, const BvhSettings& settings = {});

// Reorders prims into the BVH's leaf order.
std::vector<abi::Prim> reorder(const std::vector<abi::Prim>& prims, const FlatBvh& bvh);

}  // namespace apm
