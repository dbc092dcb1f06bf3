#include "engine/cl/cl_context.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>

namespace apm {

namespace {

const char* find_source(std::span<const kernels::KernelSource> library,
                        const std::string& file) {
    for (const auto& k : library)
        if (file == k.name) return k.source;
    throw ClError(fmt::format("no embedded kernel named '{}'", file));
}

struct Found {
    cl::Device device;
    DeviceInfo info;
    std::string platform_version;  // for the program cache's key
};

const char* type_name(cl_device_type t) {
    if (t & CL_DEVICE_TYPE_CPU) return "cpu";
    if (t & CL_DEVICE_TYPE_GPU) return "gpu";
    if (t & CL_DEVICE_TYPE_ACCELERATOR) return "accelerator";
    return "other";
}

// Every device in index order, with its handle.
std::vector<Found> enumerate() {
    std::vector<Found> out;
    // clGetPlatformIDs fails (rather than returning none) when no ICD is installed.
    cl_uint n = 0;
    if (clGetPlatformIDs(0, nullptr, &n) != CL_SUCCESS || n == 0) return out;
    std::vector<cl::Platform> platforms;
    cl::Platform::get(&platforms);
    for (auto& p : platforms) {
        std::vector<cl::Device> devices;
        if (p.getDevices(CL_DEVICE_TYPE_ALL, &devices) != CL_SUCCESS) continue;
        for (auto& d : devices) {
            DeviceInfo i;
            i.index = static_cast<int>(out.size());
            i.platform = p.getInfo<CL_PLATFORM_NAME>();
            i.name = d.getInfo<CL_DEVICE_NAME>();
            i.type = type_name(d.getInfo<CL_DEVICE_TYPE>());
            i.compute_units = d.getInfo<CL_DEVICE_MAX_COMPUTE_UNITS>();
            i.global_memory = d.getInfo<CL_DEVICE_GLOBAL_MEM_SIZE>();
            i.max_allocation = d.getInfo<CL_DEVICE_MAX_MEM_ALLOC_SIZE>();
            i.max_work_group = d.getInfo<CL_DEVICE_MAX_WORK_GROUP_SIZE>();
            i.version = d.getInfo<CL_DEVICE_VERSION>();
            out.push_back({d, i, p.getInfo<CL_PLATFORM_VERSION>()});
        }
    }
    return out;
}

bool is_index(std::string_view s) {
    return !s.empty() && s.size() <= 6 &&
           std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}

std::string available(const std::vector<Found>& all) {
    std::vector<std::string> items;
    for (const auto& f : all)
        items.push_back(
            fmt::format("{} {} '{}'", f.info.index, f.info.type, f.info.name));
    return fmt::format("{}", fmt::join(items, ", "));
}

}  // namespace

std::string DeviceInfo::description() const {
    return fmt::format("{} / {}", platform, name);
}

std::vector<DeviceInfo> list_devices() {
    std::vector<DeviceInfo> out;
    for (auto& f : enumerate()) out.push_back(f.info);
    return out;
}

void check_device_spec(std::string_view spec) {
    if (spec.empty() || spec == "cpu" || spec == "gpu" || spec == "accelerator" ||
        is_index(spec))
        return;
    throw std::invalid_argument(fmt::format(
        "'{}' is not a device: expected cpu, gpu, accelerator or a device index "
        "(apm-engine info --devices lists them)",
        spec.substr(0, 40)));
}

ClContext::ClContext(std::string_view spec, Profile* profile) : profile_(profile) {
    std::string from = "--device";
    if (spec.empty()) {
        const char* env = std::getenv(kDeviceEnv);
        if (env && *env) {
            spec = env;
            from = kDeviceEnv;
            try {
                check_device_spec(spec);
            } catch (const std::invalid_argument& e) {
                throw ClError(fmt::format("{}: {}", kDeviceEnv, e.what()));
            }
        }
    }
    const std::vector<Found> all = enumerate();
    if (all.empty())
        throw ClError(
            "no OpenCL platform found (install pocl-opencl-icd: scripts/setup.sh does)");
    const Found* chosen = nullptr;
    if (spec.empty()) {  // the first CPU device, else the first of any kind
        for (const auto& f : all)
            if (f.info.type == "cpu" && !chosen) chosen = &f;
        if (!chosen) chosen = &all.front();
    } else if (is_index(spec)) {
        const size_t i = std::stoul(std::string(spec));
        if (i >= all.size())
            throw ClError(fmt::format("{} {}: there is no device {} (devices: {})", from,
                                      spec, i, available(all)));
        chosen = &all[i];
    } else {
        for (const auto& f : all)
            if (f.info.type == spec && !chosen) chosen = &f;
        if (!chosen)
            throw ClError(fmt::format("{} {}: no OpenCL {} device (devices: {})", from,
                                      spec, spec, available(all)));
    }
    device_ = chosen->device;
    info_ = chosen->info;
    // Every kernel is launched in work-groups of kLocalSize (engine/cl/device_scene.h).
    if (info_.max_work_group < kLocalSize)
        throw ClError(
            fmt::format("device {} '{}' allows work-groups of at most {} work-items; the "
                        "kernels use {}",
                        info_.index, info_.name, info_.max_work_group, kLocalSize));
    context_ = cl::Context(device_);
    cache_ = std::make_unique<ProgramCache>(
        kernel_cache_folder(),
        DeviceIdentity{info_.name, info_.version, device_.getInfo<CL_DRIVER_VERSION>(),
                       chosen->platform_version});
    if (profile_) {
        queue_ = cl::CommandQueue(context_, device_, CL_QUEUE_PROFILING_ENABLE);
    } else {
        queue_ = cl::CommandQueue(context_, device_);
    }
}

void ClContext::launch(cl::Kernel& kernel, const cl::NDRange& global,
                       const cl::NDRange& local) {
    if (!profile_) {
        queue_.enqueueNDRangeKernel(kernel, cl::NullRange, global, local);
        return;
    }
    const Profile::Clock::time_point enqueued = Profile::Clock::now();
    cl::Event event;
    queue_.enqueueNDRangeKernel(kernel, cl::NullRange, global, local, nullptr, &event);
    profile_->add_launch(kernel.getInfo<CL_KERNEL_FUNCTION_NAME>(), event(), enqueued);
}

cl::Program ClContext::build(const std::string& file, const std::string& extra) const {
    return build(kernels::sources(), file, extra);
}

cl::Program ClContext::build(std::span<const kernels::KernelSource> library,
                             const std::string& file, const std::string& extra) const {
    const std::string_view source = find_source(library, file);
    const std::string options = std::string(kernels::base_options()) + " " + extra;
    if (std::optional<cl::Program> cached =
            cache_->load(context_, device_, file, source, options)) {
        ++counts_.from_cache;
        return *cached;
    }
    cl::Program program(context_, std::string(source));
    try {
        program.build(std::vector<cl::Device>{device_}, options.c_str());
    } catch (const cl::Error&) {
        std::string log = program.getBuildInfo<CL_PROGRAM_BUILD_LOG>(device_);
        throw ClError(fmt::format("building kernel {} failed (options: {}):\n{}", file,
                                  options, log));
    }
    ++counts_.from_source;
    cache_->store(program, file, source, options);
    return program;
}

}  // namespace apm
