#include "engine/cli/version.h"

#include <OpenImageIO/oiioversion.h>
#include <embree3/rtcore_config.h>
#include <fmt/format.h>
#include <oneapi/tbb/version.h>
#include <spdlog/version.h>

#include <CLI/Version.hpp>
#include <nanoflann.hpp>
#include <nlohmann/json.hpp>

#include "engine/cl/cl_context.h"
#include "engine/job/render_job.h"

namespace apm::cli {

std::string version_text() {
    std::string device;
    try {
        device = ClContext().description();
    } catch (const std::exception& e) {
        device = fmt::format("none ({})", e.what());
    }
    return fmt::format(
        "apm-engine {}\n"
        "opencl     {}\n"
        "embree     {}\n"
        "oiio       {}\n"
        "nanoflann  {}.{}.{}\n"
        "tbb        {}\n"
        "spdlog     {}.{}.{}\n"
        "fmt        {}.{}.{}\n"
        "json       {}.{}.{}\n"
        "cli11      {}\n",
        engine_version(), device, RTC_VERSION_STRING, OIIO_VERSION_STRING,
        NANOFLANN_VERSION >> 8, (NANOFLANN_VERSION >> 4) & 0xf, NANOFLANN_VERSION & 0xf,
        TBB_VERSION_STRING, SPDLOG_VER_MAJOR, SPDLOG_VER_MINOR, SPDLOG_VER_PATCH,
        FMT_VERSION / 10000, FMT_VERSION / 100 % 100, FMT_VERSION % 100,
        NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR,
        NLOHMANN_JSON_VERSION_PATCH, CLI11_VERSION);
}

}  // namespace apm::cli
