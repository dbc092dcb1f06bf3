// The OpenCL device (PoCL's CPU device by default, or the one the user chose) and the
// building of the embedded kernel programs. Every OpenCL failure becomes a ClError with
// a readable message. docs/DEVICES.md lists what the kernels assume of a device.
#pragma once

#include <CL/opencl.hpp>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "engine/cl/kernel_sources.h"
#include "engine/cl/program_cache.h"
#include "engine/profile/profile.h"

namespace apm {

class ClError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

// A fixed work-group size: PoCL generates machine code per (kernel, local size), so a
// varying size would recompile (docs/PERFORMANCE.md, "PoCL pitfalls", 3). A device must
// allow it (docs/DEVICES.md).
constexpr size_t kLocalSize = 64;

// One OpenCL device as `apm-engine info --devices` lists it. `index` counts the devices
// of every platform in platform order: the INDEX of --device and APM_DEVICE.
struct DeviceInfo {
    int index = 0;
    std::string platform, name, type;  // type: cpu, gpu, accelerator or other
    uint32_t compute_units = 0;
    uint64_t global_memory = 0, max_allocation = 0;  // bytes
    size_t max_work_group = 0;
    std::string version;  // the device's OpenCL version string
    // "Platform / device", for the stats and `apm-engine info`.
    std::string description() const;
};

// Every device of every platform; empty when no OpenCL platform is installed.
std::vector<DeviceInfo> list_devices();

// Throws std::invalid_argument unless `spec` is a device choice: cpu, gpu,
// accelerator, a device index, or empty (the default).
void check_device_spec(std::string_view spec);

// The environment variable that chooses the device when no --device is given.
inline constexpr const char* kDeviceEnv = "APM_DEVICE";

class ClContext {
  public:
    // Opens the device `spec` names (check_device_spec); an empty spec reads APM_DEVICE,
    // and when that is unset too picks the first CPU device (PoCL), else the first device
    // of any kind. Throws ClError when the choice matches no device, naming those there
    // are (or the package that provides one). With a `profile` (render --profile), which
    // must outlive the context, the queue is made with CL_QUEUE_PROFILING_ENABLE and
    // every launch() goes into it; without one the queue is as it always was.
    explicit ClContext(std::string_view spec = "", Profile* profile = nullptr);

    // Builds kernels_cl/FILE from the embedded sources with the base options of
    // kernels_cl/kernels.json plus `extra_options` (-D knobs), or loads it from the
    // program cache (program_cache.h) when it was built before. A failed build throws
    // ClError carrying the full build log.
    cl::Program build(const std::string& file,
                      const std::string& extra_options = "") const;
    // The same for FILE of another embedded kernel library (the tests' own kernels),
    // with the same base options.
    cl::Program build(std::span<const kernels::KernelSource> library,
                      const std::string& file,
                      const std::string& extra_options = "") const;

    const cl::Context& context() const { return context_; }
    const cl::Device& device() const { return device_; }
    cl::CommandQueue& queue() { return queue_; }
    // Enqueues `kernel` over `global` in work-groups of kLocalSize (or `local`); when
    // profiling, its event goes into the profile.
    void launch(cl::Kernel& kernel, const cl::NDRange& global,
                const cl::NDRange& local = cl::NDRange(kLocalSize));
    // The profile being recorded, or null when not profiling (the stages' StageTimer).
    Profile* profile() const { return profile_; }
    // "Platform / device", for the stats and `apm-engine info`.
    std::string description() const { return info_.description(); }
    const DeviceInfo& info() const { return info_; }
    const ProgramCache& program_cache() const { return *cache_; }
    // How the programs of this context were built: compiled, or loaded from the cache.
    struct BuildCounts {
        int from_source = 0, from_cache = 0;
    };
    BuildCounts build_counts() const { return counts_; }

  private:
    cl::Context context_;
    cl::Device device_;
    cl::CommandQueue queue_;
    DeviceInfo info_;
    Profile* profile_ = nullptr;
    std::unique_ptr<ProgramCache> cache_;  // its folder read when the context opens
    mutable BuildCounts counts_;
};

// Buffer helpers: upload a vector (read-only), allocate, read back.
template <typename T>
cl::Buffer upload(const ClContext& cl, const std::vector<T>& data) {
    // A zero-sized buffer is invalid in OpenCL: keep one element of padding.
    size_t bytes = std::max<size_t>(1, data.size()) * sizeof(T);
    std::vector<T> padded = data.empty() ? std::vector<T>(1) : std::vector<T>();
    const void* src = data.empty() ? padded.data() : data.data();
    return cl::Buffer(cl.context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR, bytes,
                      const_cast<void*>(src));
}

template <typename T>
void read_back(ClContext& cl, const cl::Buffer& buf, std::vector<T>& out, size_t count) {
    out.resize(count);
    if (count)
        cl.queue().enqueueReadBuffer(buf, CL_TRUE, 0, count * sizeof(T), out.data());
}

// Sets every argument of `kernel` in order: set_args(k, a, b, c) is k.setArg(0, a),
// k.setArg(1, b), k.setArg(2, c).
template <typename... Args>
void set_args(cl::Kernel& kernel, const Args&... args) {
    cl_uint index = 0;
    (kernel.setArg(index++, args), ...);
}

}  // namespace apm
