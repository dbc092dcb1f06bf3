// The OpenCL device choice: --device, APM_DEVICE and `info --devices`, on the two
// identical devices PoCL offers with POCL_DEVICES="pthread pthread".
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <stdexcept>

#include "engine/cl/cl_context.h"
#include "tests/support/files.h"
#include "tests/support/images.h"
#include "tests/support/run.h"

namespace {

using apm::test::read_exr;
using apm::test::read_file;
using apm::test::TempDir;

const char* kTwoDevices = "POCL_DEVICES='pthread pthread' ";
const char* kSmall =
    "--set image.width=40 --set image.height=60 --set photons.global=5000 "
    "--set photons.caustic=1000 --set sampling.aa=2 --set sampling.light_samples=4 "
    "--mode conventional --quiet";

apm::test::CommandResult engine(const std::string& env, const std::string& args) {
    return apm::test::run(env + apm::test::engine_command(args));
}

std::string render_args(const std::string& out, const std::string& extra) {
    return "render scenes/cornell.yaml -o '" + out + "' " + kSmall + " " + extra;
}

int lines(const std::string& s) {
    return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

TEST(DeviceSpec, AcceptsKindsAndIndicesOnly) {
    for (const char* ok : {"", "cpu", "gpu", "accelerator", "0", "12"})
        EXPECT_NO_THROW(apm::check_device_spec(ok)) << ok;
    for (const char* bad : {"CPU", "-1", "1.5", "gpu0", " 1", "pthread"})
        EXPECT_THROW(apm::check_device_spec(bad), std::invalid_argument) << bad;
}

TEST(DeviceChoice, InfoListsBothPoclDevicesWithoutAScene) {
    auto r = engine(kTwoDevices, "info --devices");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_EQ(lines(r.out), 3) << r.out;  // a header and one line per device
    EXPECT_NE(r.out.find("\n0      cpu"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("\n1      cpu"), std::string::npos) << r.out;
}

// The second device renders the same image as the first (the kernels are deterministic
// per seed), and the stats say which of the two same-named devices it was.
TEST(DeviceChoice, SecondDeviceByIndexAndByEnvironment) {
    TempDir dir("device");
    const std::string a = dir.file("a.exr"), b = dir.file("b.exr"), c = dir.file("c.exr");
    auto ra = engine(kTwoDevices, render_args(a, "--device 0"));
    auto rb = engine(kTwoDevices, render_args(b, "--device 1"));
    auto rc = engine(std::string(kTwoDevices) + "APM_DEVICE=1 ", render_args(c, ""));
    ASSERT_EQ(ra.code, 0) << ra.err;
    ASSERT_EQ(rb.code, 0) << rb.err;
    ASSERT_EQ(rc.code, 0) << rc.err;
    auto stats = [&](const std::string& exr) {
        return nlohmann::json::parse(
            read_file(exr.substr(0, exr.size() - 4) + ".stats.json"));
    };
    const auto sa = stats(a), sb = stats(b), sc = stats(c);
    EXPECT_EQ(sa["device_index"], 0);
    EXPECT_EQ(sb["device_index"], 1);
    EXPECT_EQ(sc["device_index"], 1);
    EXPECT_EQ(sa["device"], sb["device"]);  // same name: only the index tells them apart
    const auto ia = read_exr(a), ib = read_exr(b);
    ASSERT_EQ(ia.pixels.size(), ib.pixels.size());
    EXPECT_TRUE(ia.pixels == ib.pixels);
}

TEST(DeviceChoice, MissingDeviceIsOneErrorLineAndWritesNothing) {
    TempDir dir("device_missing");
    const std::string out = dir.file("x.exr");
    for (const std::string& choice :
         {std::string("--device gpu"), std::string("--device 7")}) {
        auto r = engine("", render_args(out, choice));
        EXPECT_EQ(r.code, 1) << choice;
        EXPECT_EQ(lines(r.err), 1) << r.err;
        EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
        EXPECT_NE(r.err.find("devices: 0 cpu"), std::string::npos) << r.err;
        EXPECT_FALSE(std::filesystem::exists(out));
    }
    auto env = engine("APM_DEVICE=accelerator ", render_args(out, ""));
    EXPECT_EQ(env.code, 1);
    EXPECT_NE(env.err.find("APM_DEVICE accelerator"), std::string::npos) << env.err;
    auto bad_env = engine("APM_DEVICE=fast ", render_args(out, ""));
    EXPECT_EQ(bad_env.code, 1);
    EXPECT_NE(bad_env.err.find("APM_DEVICE: 'fast' is not a device"), std::string::npos)
        << bad_env.err;
    auto bad = engine("", render_args(out, "--device fast"));
    EXPECT_EQ(bad.code, 2);  // a bad command line
    EXPECT_FALSE(std::filesystem::exists(out));
}

}  // namespace
