// The OpenCL BVH traversal (tests/kernels_cl/trace_rays.cl over the Embree-built flat
// BVH) against Embree's own intersector (rtcIntersect1 / rtcOccluded1) on random rays.
#include <embree3/rtcore.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>

#include "engine/accel/bvh_builder.h"
#include "engine/accel/embree_scene.h"
#include "engine/cl/device_scene.h"
#include "tests/kernels_cl/test_kernels.h"

namespace apm {
namespace {

abi::Float3 f3(float x, float y, float z) { return {x, y, z}; }

// A cluttered box: spheres, quads and many small triangles, overlapping freely.
std::vector<abi::Prim> random_prims(std::mt19937& rng) {
    std::uniform_real_distribution<float> pos(-1, 1), size(0.02f, 0.3f);
    std::vector<abi::Prim> prims;
    auto planar = [&](int type, float s) {
        abi::Prim p{};
        p.type = type;
        p.p0 = f3(pos(rng), pos(rng), pos(rng));
        p.e1 = f3(s * pos(rng), s * pos(rng), s * pos(rng));
        p.e2 = f3(s * pos(rng), s * pos(rng), s * pos(rng));
        float nx = p.e1.y * p.e2.z - p.e1.z * p.e2.y,
              ny = p.e1.z * p.e2.x - p.e1.x * p.e2.z,
              nz = p.e1.x * p.e2.y - p.e1.y * p.e2.x,
              l = std::sqrt(nx * nx + ny * ny + nz * nz);
        p.n = f3(nx / l, ny / l, nz / l);
        return p;
    };
    for (int i = 0; i < 60; ++i) {
        abi::Prim p{};
        p.type = APM_PRIM_SPHERE;
        float r = size(rng);
        p.p0 = f3(pos(rng), pos(rng), pos(rng));
        p.e1 = f3(r, r * r, 0);
        prims.push_back(p);
    }
    for (int i = 0; i < 200; ++i) prims.push_back(planar(APM_PRIM_QUAD, size(rng)));
    for (int i = 0; i < 5000; ++i) prims.push_back(planar(APM_PRIM_TRIANGLE, 0.15f));
    return prims;
}

// Random rays through the box: origin, tmin, direction, tmax (8 floats per ray).
std::vector<float> random_rays(std::mt19937& rng, int n) {
    std::uniform_real_distribution<float> pos(-1.5f, 1.5f), dir(-1, 1), len(0.1f, 3.0f);
    std::vector<float> rays(8 * n);
    for (int i = 0; i < n; ++i) {
        float d[3];
        float l;
        do {
            d[0] = dir(rng), d[1] = dir(rng), d[2] = dir(rng);
            l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        } while (l < 0.1f || l > 1);
        float* r = &rays[8 * i];
        r[0] = pos(rng), r[1] = pos(rng), r[2] = pos(rng), r[3] = 0;
        r[4] = d[0] / l, r[5] = d[1] / l, r[6] = d[2] / l;
        r[7] = i % 2 ? INFINITY : len(rng);  // half bounded, like shadow rays
    }
    return rays;
}

struct TraceResults {
    std::vector<float> t;
    std::vector<int> prim, occluded;
};

// Runs trace_rays.cl's <prefix>_Closest and <prefix>_Occluded kernels on the rays.
TraceResults trace(ClContext& cl, const cl::Program& program, const std::string& prefix,
                   const FlatBvh& bvh, const std::vector<abi::Prim>& prims,
                   const std::vector<float>& rays) {
    const int n = static_cast<int>(rays.size() / 8);
    cl::Buffer nodes = upload(cl, bvh.nodes), pbuf = upload(cl, prims),
               rbuf = upload(cl, rays);
    cl::Buffer tbuf(cl.context(), CL_MEM_WRITE_ONLY, n * sizeof(float));
    cl::Buffer ibuf(cl.context(), CL_MEM_WRITE_ONLY, n * sizeof(int));
    cl::Buffer obuf(cl.context(), CL_MEM_WRITE_ONLY, n * sizeof(int));
    cl::Kernel closest(program, (prefix + "_Closest").c_str()),
        occluded(program, (prefix + "_Occluded").c_str());
    closest.setArg(0, nodes), closest.setArg(1, pbuf), closest.setArg(2, rbuf);
    closest.setArg(3, tbuf), closest.setArg(4, ibuf), closest.setArg(5, n);
    occluded.setArg(0, nodes), occluded.setArg(1, pbuf), occluded.setArg(2, rbuf);
    occluded.setArg(3, obuf), occluded.setArg(4, n);
    cl.queue().enqueueNDRangeKernel(closest, cl::NullRange, global_range(n),
                                    cl::NDRange(kLocalSize));
    cl.queue().enqueueNDRangeKernel(occluded, cl::NullRange, global_range(n),
                                    cl::NDRange(kLocalSize));
    TraceResults r;
    read_back(cl, tbuf, r.t, n);
    read_back(cl, ibuf, r.prim, n);
    read_back(cl, obuf, r.occluded, n);
    return r;
}

TEST(Traversal, MatchesEmbreeOnRandomRays) {
    std::mt19937 rng(7);
    std::vector<abi::Prim> input = random_prims(rng);
    FlatBvh bvh = build_bvh(input);
    ASSERT_LE(bvh.depth, 63);
    std::vector<abi::Prim> prims = reorder(input, bvh);

    const int n = 100000;
    std::vector<float> rays = random_rays(rng, n);
    ClContext cl;
    cl::Program program = cl.build(test_kernels::sources(), "trace_rays.cl");
    TraceResults ours = trace(cl, program, "Trace", bvh, prims, rays);
    const std::vector<float>& t = ours.t;
    const std::vector<int>&id = ours.prim, &occ = ours.occluded;

    EmbreeScene oracle(input);
    RTCIntersectContext ctx;
    int hits = 0, t_mismatch = 0, prim_mismatch = 0, occ_mismatch = 0;
    for (int i = 0; i < n; ++i) {
        const float* r = &rays[8 * i];
        RTCRayHit rh{};
        rh.ray.org_x = r[0], rh.ray.org_y = r[1], rh.ray.org_z = r[2],
        rh.ray.tnear = r[3];
        rh.ray.dir_x = r[4], rh.ray.dir_y = r[5], rh.ray.dir_z = r[6], rh.ray.tfar = r[7];
        rh.ray.mask = ~0u;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rtcInitIntersectContext(&ctx);
        rtcIntersect1(oracle.scene(), &ctx, &rh);
        bool embree_hit = rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
        bool ours_hit = id[i] >= 0;
        hits += embree_hit;
        if (embree_hit != ours_hit) {
            ++t_mismatch;
        } else if (embree_hit) {
            float tol = 1e-4f * std::max(1.0f, rh.ray.tfar);
            if (std::fabs(t[i] - rh.ray.tfar) > tol) ++t_mismatch;
            // Same primitive, unless two primitives are hit at the same distance.
            else if (bvh.order[id[i]] != rh.hit.geomID)
                ++prim_mismatch;
        }
        RTCRay sr = rh.ray;
        sr.tfar = r[7];
        rtcInitIntersectContext(&ctx);
        rtcOccluded1(oracle.scene(), &ctx, &sr);
        bool embree_occ = sr.tfar < 0;
        occ_mismatch += embree_occ != (occ[i] != 0);
    }
    std::printf(
        "rays %d, Embree hits %d, distance/hit mismatches %d, same-distance other "
        "primitive %d, occlusion mismatches %d\n",
        n, hits, t_mismatch, prim_mismatch, occ_mismatch);
    EXPECT_GT(hits, n / 4);  // the test must exercise hits as well as misses
    // Non-watertight Moller-Trumbore vs Embree's watertight test may differ only for
    // rays through shared edges, which random rays almost never hit.
    EXPECT_LE(t_mismatch, n / 20000);
    EXPECT_LE(prim_mismatch, n / 20000);
    EXPECT_LE(occ_mismatch, n / 20000);
}

// Bvh_Traverse (its own loop: both children tested at the parent, planes picked by the
// direction's sign) against the generic APM_BVH_WALK skeleton it replaced for plain
// rays: the same primitive at the same distance, bit for bit, and the same occlusion,
// on random rays and on rays from primitives' surfaces (origins on boxes' faces).
TEST(Traversal, SameHitsAsTheGenericWalkBitForBit) {
    std::mt19937 rng(11);
    std::vector<abi::Prim> input = random_prims(rng);
    FlatBvh bvh = build_bvh(input);
    std::vector<abi::Prim> prims = reorder(input, bvh);
    std::vector<float> rays = random_rays(rng, 100000);
    // Also rays leaving points on the primitives (quad corners and edges, spheres'
    // poles), some along the coordinate axes: the slab test's edge cases.
    std::uniform_int_distribution<size_t> pick(0, prims.size() - 1);
    std::uniform_real_distribution<float> dir(-1, 1);
    for (int i = 0; i < 20000; ++i) {
        const abi::Prim& p = prims[pick(rng)];
        float o[3] = {p.p0.x, p.p0.y, p.p0.z};
        if (p.type == APM_PRIM_SPHERE) o[1] += p.e1.x;
        float d[3] = {dir(rng), dir(rng), dir(rng)};
        if (i % 4 == 0) d[i / 4 % 3] = 0.0f;        // parallel to a coordinate plane
        if (i % 8 == 0) d[(i / 8 + 1) % 3] = 0.0f;  // and along an axis
        float l = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (l < 1e-3f) continue;
        float r[8] = {o[0],     o[1],     o[2],     0,
                      d[0] / l, d[1] / l, d[2] / l, i % 2 ? INFINITY : 1.0f};
        rays.insert(rays.end(), r, r + 8);
    }
    ClContext cl;
    cl::Program program = cl.build(test_kernels::sources(), "trace_rays.cl");
    TraceResults ours = trace(cl, program, "Trace", bvh, prims, rays);
    TraceResults walk = trace(cl, program, "Walk", bvh, prims, rays);
    int hits = 0, differ = 0, occ_differ = 0;
    for (size_t i = 0; i < ours.t.size(); ++i) {
        hits += walk.prim[i] >= 0;
        differ += ours.prim[i] != walk.prim[i] ||
                  std::memcmp(&ours.t[i], &walk.t[i], sizeof(float)) != 0;
        occ_differ += ours.occluded[i] != walk.occluded[i];
    }
    std::printf("rays %zu, hits %d, closest hits differing %d, occlusion differing %d\n",
                ours.t.size(), hits, differ, occ_differ);
    EXPECT_GT(hits, static_cast<int>(ours.t.size() / 4));
    EXPECT_EQ(differ, 0);
    EXPECT_EQ(occ_differ, 0);
}

TEST(Bvh, EveryPrimitiveInExactlyOneLeafAndBoundsNest) {
    std::mt19937 rng(3);
    std::vector<abi::Prim> input = random_prims(rng);
    FlatBvh bvh = build_bvh(input);
    std::vector<int> seen(input.size(), 0);
    for (uint32_t i : bvh.order) ++seen[i];
    for (int s : seen) ASSERT_EQ(s, 1);
    // Each leaf's box contains its primitives' boxes; each inner box its children's.
    for (size_t i = 0; i < bvh.nodes.size(); ++i) {
        const auto& n = bvh.nodes[i];
        auto contains = [&](const float lo[3], const float hi[3]) {
            for (int a = 0; a < 3; ++a)
                if (lo[a] < n.bmin[a] - 1e-6f || hi[a] > n.bmax[a] + 1e-6f) return false;
            return true;
        };
        if (n.count > 0) {
            for (int k = 0; k < n.count; ++k) {
                float lo[3], hi[3];
                prim_bounds(input[bvh.order[n.offset + k]], lo, hi);
                ASSERT_TRUE(contains(lo, hi)) << "leaf " << i;
            }
        } else {
            for (size_t c : {i + 1, static_cast<size_t>(n.offset)})
                ASSERT_TRUE(contains(bvh.nodes[c].bmin, bvh.nodes[c].bmax))
                    << "node " << i;
        }
    }
}

}  // namespace
}  // namespace apm
