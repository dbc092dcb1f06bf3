#include "engine/cl/program_cache.h"

#include <fmt/format.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <vector>

namespace apm {

namespace fs = std::filesystem;

namespace {

// An entry: this magic, the SHA-256 of the binary (a torn or damaged file shows), the
// binary. The key is in the file's name.
constexpr char kMagic[8] = {'A', 'P', 'M', 'K', 'B', 'I', 'N', '1'};
constexpr size_t kDigest = 32;

std::string sha256(const void* data, size_t size) {
    unsigned char md[EVP_MAX_MD_SIZE];
    unsigned len = 0;
    if (EVP_Digest(data, size, md, &len, EVP_sha256(), nullptr) != 1) return {};
    return std::string(reinterpret_cast<const char*>(md), len);
}

std::string hex(const std::string& bytes) {
    std::string out;
    for (unsigned char c : bytes) out += fmt::format("{:02x}", c);
    return out;
}

}  // namespace

std::string kernel_cache_folder() {
    if (const char* dir = std::getenv(kKernelCacheEnv))
        return std::string(dir) == "off" ? std::string() : std::string(dir);
    if (const char* xdg = std::getenv("XDG_CACHE_HOME"); xdg && *xdg)
        return (fs::path(xdg) / "apm-engine").string();
    if (const char* home = std::getenv("HOME"); home && *home)
        return (fs::path(home) / ".cache" / "apm-engine").string();
    return {};
}

std::string program_key(std::string_view source, std::string_view options,
                        const DeviceIdentity& d) {
    // Lengths first, so that no two different tuples run together into one text.
    const std::string text =
        fmt::format("{} {} {} {} {} {}\n{}{}{}{}{}{}", source.size(), options.size(),
                    d.name.size(), d.version.size(), d.driver.size(), d.platform.size(),
                    source, options, d.name, d.version, d.driver, d.platform);
    return hex(sha256(text.data(), text.size()));
}

ProgramCache::ProgramCache(std::string folder, DeviceIdentity device)
    : folder_(std::move(folder)), device_(std::move(device)) {}

std::string ProgramCache::path(const std::string& name, std::string_view source,
                               const std::string& options) const {
    const std::string stem = fs::path(name).stem().string();
    return (fs::path(folder_) /
            fmt::format("{}-{}.bin", stem, program_key(source, options, device_)))
        .string();
}

std::optional<cl::Program> ProgramCache::load(const cl::Context& context,
                                              const cl::Device& device,
                                              const std::string& name,
                                              std::string_view source,
                                              const std::string& options) const {
    if (folder_.empty()) return std::nullopt;
    std::ifstream in(path(name, source, options), std::ios::binary);
    if (!in) return std::nullopt;
    const std::string file((std::istreambuf_iterator<char>(in)), {});
    const size_t head = sizeof(kMagic) + kDigest;
    if (file.size() <= head || std::memcmp(file.data(), kMagic, sizeof(kMagic)) != 0)
        return std::nullopt;
    const char* binary = file.data() + head;
    const size_t size = file.size() - head;
    if (sha256(binary, size) != file.substr(sizeof(kMagic), kDigest)) return std::nullopt;
    cl_int status = CL_SUCCESS, err = CL_SUCCESS;
    const cl_device_id id = device();
    const unsigned char* bytes = reinterpret_cast<const unsigned char*>(binary);
    cl_program p =
        clCreateProgramWithBinary(context(), 1, &id, &size, &bytes, &status, &err);
    if (err != CL_SUCCESS || status != CL_SUCCESS) {
        if (p) clReleaseProgram(p);
        return std::nullopt;
    }
    cl::Program program(p);  // takes the reference
    if (clBuildProgram(p, 1, &id, options.c_str(), nullptr, nullptr) != CL_SUCCESS)
        return std::nullopt;
    return program;
}

void ProgramCache::store(const cl::Program& program, const std::string& name,
                         std::string_view source, const std::string& options) const {
    if (folder_.empty()) return;
    std::vector<std::vector<unsigned char>> binaries;
    if (program.getInfo(CL_PROGRAM_BINARIES, &binaries) != CL_SUCCESS ||
        binaries.size() != 1 || binaries[0].empty())
        return;
    const std::vector<unsigned char>& b = binaries[0];
    std::error_code ec;
    fs::create_directories(folder_, ec);
    const std::string target = path(name, source, options);
    // Written whole beside its name, then renamed: a process reading it meanwhile
    // sees the old entry or the new one, never half of one.
    const std::string temp =
        fmt::format("{}.tmp.{}", target, static_cast<long>(getpid()));
    {
        std::ofstream out(temp, std::ios::binary | std::ios::trunc);
        out.write(kMagic, sizeof(kMagic));
        out << sha256(b.data(), b.size());
        out.write(reinterpret_cast<const char*>(b.data()),
                  static_cast<std::streamsize>(b.size()));
        if (!out) {
            out.close();
            fs::remove(temp, ec);
            return;
        }
    }
    fs::rename(temp, target, ec);
    if (ec) fs::remove(temp, ec);
}

}  // namespace apm
