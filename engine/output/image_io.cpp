// Loads the image library's shared object (image_io.h) from beside the code that asks
// for it: the Python package holds it beside its module, an installed engine in
// lib/apm-engine/ beside bin/, a build in the build tree.
#include "engine/output/image_io.h"

#include <dlfcn.h>
#include <fmt/format.h>

#include <algorithm>
#include <filesystem>

#include "engine/output/writers.h"

namespace apm {

namespace {

namespace fs = std::filesystem;

constexpr const char* kLibrary = "libapm_image_io.so";

struct Loaded {
    const ImageIo* io = nullptr;
    std::string error;
};

// The folders the library may be in, most specific first.
std::vector<fs::path> search_path() {
    std::vector<fs::path> folders;
    std::error_code ec;
    // The object this code is linked into: the engine, a test, or the Python module.
    Dl_info info{};
    if (dladdr(reinterpret_cast<void*>(&search_path), &info) && info.dli_fname &&
        fs::path(info.dli_fname).is_absolute())
        folders.push_back(fs::path(info.dli_fname).parent_path());
    // dladdr names an executable as it was invoked (perhaps found on PATH): ask the
    // kernel instead.
    if (const fs::path exe = fs::read_symlink("/proc/self/exe", ec); !ec)
        folders.push_back(exe.parent_path());
    std::vector<fs::path> out;
    const auto add = [&](const fs::path& f) {
        const fs::path clean = f.lexically_normal();
        if (std::find(out.begin(), out.end(), clean) == out.end()) out.push_back(clean);
    };
    for (const fs::path& f : folders) {
        add(f);
        add(f / ".." / "lib" / "apm-engine");
    }
#ifdef APM_IMAGE_IO_BUILD_DIR
    add(APM_IMAGE_IO_BUILD_DIR);
#endif
    return out;
}

Loaded load() {
    std::string tried;
    for (const fs::path& folder : search_path()) {
        const fs::path file = folder / kLibrary;
        std::error_code ec;
        if (!fs::exists(file, ec)) {
            tried += (tried.empty() ? "" : ", ") + folder.string();
            continue;
        }
        void* handle = ::dlopen(file.c_str(), RTLD_LAZY | RTLD_LOCAL);
        if (!handle)
            return {nullptr,
                    fmt::format("cannot load {}: {}", file.string(), ::dlerror())};
        using Entry = const ImageIo* (*)();
        auto entry = reinterpret_cast<Entry>(::dlsym(handle, "apm_image_io"));
        if (!entry)
            return {nullptr,
                    fmt::format("cannot load {}: no apm_image_io", file.string())};
        return {entry(), {}};
    }
    return {nullptr, fmt::format("cannot find {} (looked in {})", kLibrary, tried)};
}

}  // namespace

const ImageIo& image_io() {
    static const Loaded loaded = load();  // once, whichever thread comes first
    if (!loaded.io) throw OutputError(loaded.error);
    return *loaded.io;
}

}  // namespace apm
