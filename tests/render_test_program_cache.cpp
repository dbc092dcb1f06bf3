// The kernel program cache (engine/cl/program_cache.h): a change of source, options or
// device is another key, a second build loads the binary, a damaged entry is rebuilt,
// and programs loaded from the cache render the same image bit for bit.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "engine/cl/cl_context.h"
#include "engine/cl/program_cache.h"
#include "tests/support/files.h"
#include "tests/support/render.h"

namespace fs = std::filesystem;

namespace {

using apm::ClContext;
using apm::test::TempDir;

// APM_KERNEL_CACHE pointed at `folder` for the object's life.
class CacheFolder {
  public:
    explicit CacheFolder(const std::string& folder) {
        if (const char* old = std::getenv(apm::kKernelCacheEnv)) old_ = old;
        setenv(apm::kKernelCacheEnv, folder.c_str(), 1);
    }
    ~CacheFolder() {
        if (old_.empty())
            unsetenv(apm::kKernelCacheEnv);
        else
            setenv(apm::kKernelCacheEnv, old_.c_str(), 1);
    }

  private:
    std::string old_;
};

std::vector<fs::path> entries(const TempDir& dir) {
    std::vector<fs::path> out;
    for (const auto& e : fs::directory_iterator(dir.path())) out.push_back(e.path());
    return out;
}

TEST(ProgramCache, TheKeyChangesWithSourceOptionsAndDevice) {
    const apm::DeviceIdentity d{"cpu", "OpenCL 3.0", "3.1", "PoCL 3.1"};
    const std::string k = apm::program_key("kernel void f() {}", "-cl-std=CL1.2", d);
    EXPECT_EQ(k.size(), 64u);
    EXPECT_EQ(k, apm::program_key("kernel void f() {}", "-cl-std=CL1.2", d));
    EXPECT_NE(k, apm::program_key("kernel void g() {}", "-cl-std=CL1.2", d));
    EXPECT_NE(k, apm::program_key("kernel void f() {}", "-cl-std=CL1.2 -DX=1", d));
    for (int field = 0; field < 4; ++field) {
        apm::DeviceIdentity other = d;
        std::string* f[] = {&other.name, &other.version, &other.driver, &other.platform};
        *f[field] += "x";
        EXPECT_NE(k, apm::program_key("kernel void f() {}", "-cl-std=CL1.2", other))
            << field;
    }
    // Text moved from the source into the options is another key too.
    EXPECT_NE(apm::program_key("ab", "c", d), apm::program_key("a", "bc", d));
}

TEST(ProgramCache, ASecondBuildLoadsTheBinaryAndADamagedEntryIsRebuilt) {
    TempDir dir;
    CacheFolder use(dir.str());
    {
        ClContext cl;
        cl.build("shade.cl");
        EXPECT_EQ(cl.build_counts().from_source, 1);
        EXPECT_EQ(cl.build_counts().from_cache, 0);
    }
    ASSERT_EQ(entries(dir).size(), 1u);
    const fs::path entry = entries(dir).front();
    {
        ClContext cl;
        cl::Program p = cl.build("shade.cl");
        EXPECT_EQ(cl.build_counts().from_cache, 1);
        EXPECT_EQ(cl.build_counts().from_source, 0);
        cl::Kernel k(p, "Shade_Direct");  // a usable program
        // Other options are another entry, compiled.
        cl.build("shade.cl", "-DAPM_CACHE_TEST=1");
        EXPECT_EQ(cl.build_counts().from_source, 1);
        EXPECT_EQ(entries(dir).size(), 2u);
    }
    const auto size = fs::file_size(entry);
    // A flipped byte, a truncated file, an empty file, garbage: each rebuilt from
    // source and rewritten whole (the next context loads it again).
    auto flip = [&] {
        std::fstream f(entry, std::ios::in | std::ios::out | std::ios::binary);
        f.seekg(static_cast<std::streamoff>(size / 2));
        char c = 0;
        f.get(c);
        f.seekp(static_cast<std::streamoff>(size / 2));
        f.put(static_cast<char>(c ^ 0x5a));
    };
    auto truncate = [&] { fs::resize_file(entry, size / 3); };
    auto empty = [&] { fs::resize_file(entry, 0); };
    auto garbage = [&] { std::ofstream(entry, std::ios::binary) << "not a program"; };
    int round = 0;
    for (const std::function<void()>& damage :
         std::vector<std::function<void()>>{flip, truncate, empty, garbage}) {
        SCOPED_TRACE(round++);
        damage();
        {
            ClContext cl;
            cl::Program p = cl.build("shade.cl");
            EXPECT_EQ(cl.build_counts().from_source, 1);
            EXPECT_EQ(cl.build_counts().from_cache, 0);
            cl::Kernel k(p, "Shade_Direct");
        }
        EXPECT_EQ(fs::file_size(entry), size);
        ClContext cl;
        cl.build("shade.cl");
        EXPECT_EQ(cl.build_counts().from_cache, 1);
    }
}

TEST(ProgramCache, OffBuildsFromSourceAndStoresNothing) {
    TempDir dir;
    CacheFolder use("off");
    ClContext cl;
    EXPECT_EQ(cl.program_cache().folder(), "");
    cl.build("shade.cl");
    cl.build("shade.cl");
    EXPECT_EQ(cl.build_counts().from_source, 2);
    EXPECT_TRUE(entries(dir).empty());
}

TEST(ProgramCache, CachedProgramsRenderTheSameImage) {
    TempDir dir;
    CacheFolder use(dir.str());
    const std::vector<apm::Override> small = {
        {"image.width", "48"},           {"image.height", "72"},
        {"adaptive.global", "3000"},     {"adaptive.caustic", "500"},
        {"sampling.light_samples", "4"}, {"sampling.aa", "2"}};
    const apm::Scene scene = apm::load_scene("scenes/cornell.yaml", small);
    ClContext cold;
    const apm::RenderResult a = apm::render(scene, cold);
    EXPECT_GT(cold.build_counts().from_source, 0);
    EXPECT_EQ(cold.build_counts().from_cache, 0);
    ClContext warm;
    const apm::RenderResult b = apm::render(scene, warm);
    EXPECT_EQ(warm.build_counts().from_source, 0);
    EXPECT_EQ(warm.build_counts().from_cache, cold.build_counts().from_source);
    ASSERT_FALSE(a.frame.beauty.empty());
    EXPECT_TRUE(a.frame.beauty == b.frame.beauty);
    EXPECT_TRUE(a.frame.direct == b.frame.direct);
    EXPECT_TRUE(a.frame.caustic == b.frame.caustic);
    EXPECT_TRUE(a.frame.indirect == b.frame.indirect);
    EXPECT_TRUE(a.frame.refine_aa == b.frame.refine_aa);
}

}  // namespace
