// The structs and constants of kernels_cl/include/apm/abi.h are the same on the host
// and on the device: the probe kernel (tests/kernels_cl/abi_probe.cl) reports sizeof and
// offsetof of every field and the value of every APM_* constant as the device compiler
// sees them, in the order of the generated apm/abi_table.h, and the host fills the same
// table; a constant or a layout that differs is reported by name.
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "apm/abi_table.h"
#include "engine/cl/device_scene.h"
#include "tests/kernels_cl/test_kernels.h"

namespace apm {
namespace {

using namespace abi;

struct View {                   // one side's values, in the order of apm/abi_table.h
    std::vector<int> layout;    // struct sizes, then each field's offset and size
    std::vector<int64_t> ints;  // each constant converted to long and to float
    std::vector<float> floats;
};

struct Names {
    std::vector<std::string> layout, constants;
};

Names names() {
    Names n;
#define NAME_STRUCT(T) n.layout.push_back(#T);
#define NAME_FIELD(T, f)                     \
    n.layout.push_back(#T "." #f " offset"); \
    n.layout.push_back(#T "." #f " size");
#define NAME_CONSTANT(C) n.constants.push_back(#C);
    APM_ABI_STRUCTS(NAME_STRUCT)
    APM_ABI_FIELDS(NAME_FIELD)
    APM_ABI_CONSTANTS(NAME_CONSTANT)
    return n;
}

View host_view() {
    View h;
#define HOST_STRUCT(T) h.layout.push_back(sizeof(T));
#define HOST_FIELD(T, f)                \
    h.layout.push_back(offsetof(T, f)); \
    h.layout.push_back(sizeof(T::f));
#define HOST_CONSTANT(C)                       \
    h.ints.push_back(static_cast<int64_t>(C)); \
    h.floats.push_back(static_cast<float>(C));
    APM_ABI_STRUCTS(HOST_STRUCT)
    APM_ABI_FIELDS(HOST_FIELD)
    APM_ABI_CONSTANTS(HOST_CONSTANT)
    return h;
}

View device_view(ClContext& cl, const cl::Program& program) {
    const View host = host_view();
    cl::Buffer layout(cl.context(), CL_MEM_WRITE_ONLY, host.layout.size() * sizeof(int));
    cl::Buffer ints(cl.context(), CL_MEM_WRITE_ONLY, host.ints.size() * sizeof(cl_long));
    cl::Buffer floats(cl.context(), CL_MEM_WRITE_ONLY,
                      host.floats.size() * sizeof(float));
    cl::Kernel probe(program, "Abi_Probe");
    set_args(probe, layout, ints, floats);
    cl.queue().enqueueNDRangeKernel(probe, cl::NullRange, cl::NDRange(1));
    View d;
    read_back(cl, layout, d.layout, host.layout.size());
    read_back(cl, ints, d.ints, host.ints.size());
    read_back(cl, floats, d.floats, host.floats.size());
    return d;
}

// The names of the entries in which the device differs from the host.
std::vector<std::string> mismatches(const View& device) {
    const View host = host_view();
    const Names n = names();
    std::vector<std::string> out;
    for (size_t i = 0; i < host.layout.size(); ++i)
        if (host.layout[i] != device.layout[i]) out.push_back(n.layout[i]);
    for (size_t i = 0; i < host.ints.size(); ++i)
        if (host.ints[i] != device.ints[i] || host.floats[i] != device.floats[i])
            out.push_back(n.constants[i]);
    return out;
}

// The probe built from its embedded source with `insert` placed after `after`.
cl::Program tampered_probe(const ClContext& cl, const std::string& after,
                           const std::string& insert) {
    std::string source;
    for (const auto& k : test_kernels::sources())
        if (std::string(k.name) == "abi_probe.cl") source = k.source;
    size_t at = source.find(after);
    if (at == std::string::npos) throw std::runtime_error("probe source lacks " + after);
    source.insert(at + after.size(), insert);
    cl::Program program(cl.context(), source);
    program.build(std::vector<cl::Device>{cl.device()}, kernels::base_options());
    return program;
}

TEST(Abi, HostAndDeviceAgreeOnEveryFieldAndConstant) {
    ClContext cl;
    EXPECT_EQ(
        mismatches(device_view(cl, cl.build(test_kernels::sources(), "abi_probe.cl"))),
        std::vector<std::string>{});
    // The table covers every struct (13, each with its fields) and constant of abi.h.
    EXPECT_GE(host_view().layout.size(), 13u + 2 * 100u);
    EXPECT_GE(host_view().ints.size(), 20u);
}

TEST(Abi, AConstantThatDiffersOnTheDeviceIsReported) {
    ClContext cl;
    cl::Program probe =
        tampered_probe(cl, "#define APM_MAT_PHONG " + std::to_string(APM_MAT_PHONG), "7");
    EXPECT_EQ(mismatches(device_view(cl, probe)),
              std::vector<std::string>{"APM_MAT_PHONG"});
}

TEST(Abi, ALayoutThatDiffersOnTheDeviceIsReported) {
    ClContext cl;
    cl::Program probe = tampered_probe(cl, "typedef struct Camera {", " int inserted;");
    std::vector<std::string> reported = mismatches(device_view(cl, probe));
    ASSERT_FALSE(reported.empty());
    EXPECT_EQ(reported.front(), "Camera");
    for (const std::string& name : reported)
        EXPECT_EQ(name.rfind("Camera", 0), 0u) << name;
}

}  // namespace
}  // namespace apm
