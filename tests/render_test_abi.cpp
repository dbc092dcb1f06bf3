// The shared structs of kernels_cl/include/apm/abi.h have the same layout on the host
// and on the device: the probe kernel reports sizeof/offsetof as the device compiler
// sees them.
#include <gtest/gtest.h>

#include <cstddef>

#include "engine/cl/device_scene.h"

namespace apm {
namespace {

using namespace abi;

TEST(Abi, HostAndDeviceLayoutsAgree) {
    const std::vector<int> host = {sizeof(Float3),
                                   sizeof(Material),
                                   sizeof(Prim),
                                   sizeof(BvhNode),
                                   sizeof(Light),
                                   sizeof(Camera),
                                   sizeof(Photon),
                                   sizeof(EmitBatch),
                                   sizeof(CausticTarget),
                                   sizeof(EyeParams),
                                   sizeof(HitRecord),
                                   sizeof(PhotonCell),
                                   offsetof(Material, type),
                                   offsetof(Prim, material),
                                   offsetof(Prim, n),
                                   offsetof(Light, radiance),
                                   offsetof(Photon, info),
                                   offsetof(HitRecord, wo),
                                   offsetof(EmitBatch, power_scale),
                                   offsetof(EyeParams, light_samples_y)};
    ClContext cl;
    cl::Kernel probe(cl.build("abi_probe.cl"), "Abi_Probe");
    cl::Buffer out(cl.context(), CL_MEM_WRITE_ONLY, host.size() * sizeof(int));
    probe.setArg(0, out);
    cl.queue().enqueueNDRangeKernel(probe, cl::NullRange, cl::NDRange(1));
    std::vector<int> device;
    read_back(cl, out, device, host.size());
    EXPECT_EQ(host, device);
    // The layout rules of abi.h: no float3 padding crept in.
    EXPECT_EQ(sizeof(Float3), 12u);
    EXPECT_EQ(sizeof(Photon), 32u);
    EXPECT_EQ(sizeof(Prim), 64u);
    EXPECT_EQ(sizeof(BvhNode), 32u);
}

}  // namespace
}  // namespace apm
