// Built kernel programs kept on disk (docs/PERFORMANCE.md, "Kernel caches"):
// after a build from source the device's binary (CL_PROGRAM_BINARIES) is saved under
// a key of everything that decides it, and the next build with the same key loads it
// with clCreateProgramWithBinary instead of compiling. A missing, corrupt or stale
// entry is rebuilt from source without a word; a cache that cannot be written only
// costs the next process the compile.
#pragma once

#include <CL/opencl.hpp>
#include <optional>
#include <string>
#include <string_view>

namespace apm {

// Chooses the cache folder; "off" (or a set but empty value) turns the cache off.
inline constexpr const char* kKernelCacheEnv = "APM_KERNEL_CACHE";

// $APM_KERNEL_CACHE, else $XDG_CACHE_HOME/apm-engine, else $HOME/.cache/apm-engine;
// empty when the cache is off or no folder can be named.
std::string kernel_cache_folder();

// What decides a program's binary besides its source and options: the device's
// name and OpenCL version, its driver's version and its platform's version.
struct DeviceIdentity {
    std::string name, version, driver, platform;
};

// The key of a program: the SHA-256 (hex) of its source, its build options and the
// device's identity.
std::string program_key(std::string_view source, std::string_view options,
                        const DeviceIdentity& device);

class ProgramCache {
  public:
    // `folder` empty: every lookup misses and nothing is stored.
    ProgramCache(std::string folder, DeviceIdentity device);

    // The program built for `device` from the cached binary of (name, source,
    // options), or nullopt when there is none or it does not load and build.
    std::optional<cl::Program> load(const cl::Context& context, const cl::Device& device,
                                    const std::string& name, std::string_view source,
                                    const std::string& options) const;
    // Saves the binary of `program` (built from that source with those options).
    void store(const cl::Program& program, const std::string& name,
               std::string_view source, const std::string& options) const;
    // The file that holds (name, source, options), whether it exists or not.
    std::string path(const std::string& name, std::string_view source,
                     const std::string& options) const;

    const std::string& folder() const { return folder_; }

  private:
    std::string folder_;
    DeviceIdentity device_;
};

}  // namespace apm
