// The files a render writes (docs/OUTPUTS.md), each to the temporary of an AtomicFile
// (output_set.cpp): written beside the destination, renamed into place when complete.
#include "engine/output/writers.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string_view>

#include "engine/output/camera_matrices.h"
#include "engine/output/image_io.h"
#include "engine/output/layers.h"
#include "engine/output/output_set.h"
#include "engine/output/srgb.h"

namespace apm {

namespace fs = std::filesystem;

namespace {

// The dump's records are the raw abi::Photon bytes, declared little-endian in the PLY.
static_assert(std::endian::native == std::endian::little,
              "photon dump: raw records assume a little-endian host");
static_assert(sizeof(abi::Photon) == 32 && offsetof(abi::Photon, info) == 28,
              "photon dump: the PLY vertex is the 32-byte record");

// The PLY header of a dump: its vertex properties are the abi::Photon fields in order,
// so the body is the records as they are.
std::string ply_header(uint64_t caustic, uint64_t global) {
    return fmt::format(
        "ply\n"
        "format binary_little_endian 1.0\n"
        "comment apm-engine photon dump (docs/OUTPUTS.md)\n"
        "comment caustic {}\n"
        "comment global {}\n"
        "element vertex {}\n"
        "property float x\nproperty float y\nproperty float z\n"
        "property uint normal_oct\n"
        "property float power_r\nproperty float power_g\nproperty float power_b\n"
        "property uint info\n"
        "end_header\n",
        caustic, global, caustic + global);
}
constexpr size_t kMaxPlyHeader = 1024;

// The count on the header line "comment <map> N", if there is one.
std::optional<uint64_t> header_count(const std::string& header, const std::string& map) {
    const std::string key = "\ncomment " + map + " ";
    const size_t at = header.find(key);
    if (at == std::string::npos) return std::nullopt;
    const char* first = header.data() + at + key.size();
    uint64_t n = 0;
    auto [end, ec] = std::from_chars(first, header.data() + header.size(), n);
    if (ec != std::errc() || *end != '\n') return std::nullopt;
    return n;
}

// fwrite and fread take no null buffer, even for zero items (an empty vector's data()).
bool write_photons(std::FILE* f, const std::vector<abi::Photon>& p) {
    return p.empty() ||
           std::fwrite(p.data(), sizeof(abi::Photon), p.size(), f) == p.size();
}
bool read_photons(std::FILE* f, std::vector<abi::Photon>& p) {
    return p.empty() ||
           std::fread(p.data(), sizeof(abi::Photon), p.size(), f) == p.size();
}

// OIIO messages may span lines; an OutputError is one line.
std::string one_line(std::string s) {
    std::replace(s.begin(), s.end(), '\n', ' ');
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s.empty() ? "unknown error" : s;
}

[[noreturn]] void fail(const std::string& path, const std::string& reason) {
    throw OutputError(fmt::format("cannot write {}: {}", path, one_line(reason)));
}

constexpr const char* kNoSpace = "no space left on device";

// Whether the file system holding `file` has no block left. OIIO's messages need not
// carry errno, so a failed write is named by the state it left: its temporary has
// taken whatever space there was.
// (A file system reporting no blocks at all, as some pseudo ones do, is not full.)
bool file_system_full(const std::string& file) {
    fs::path folder = fs::path(file).parent_path();
    if (folder.empty()) folder = ".";
    struct statvfs st {};
    return ::statvfs(folder.c_str(), &st) == 0 && st.f_blocks > 0 && st.f_bfree == 0;
}

// A write of `to` that failed with `reason`: ENOSPC is named as such.
[[noreturn]] void fail_io(const AtomicFile& to, const std::string& reason, int err = 0) {
    if (err == ENOSPC || file_system_full(to.temp_path())) fail(to.path(), kNoSpace);
    fail(to.path(), reason);
}

// A write that reported success but filled the file system: part of it may be
// missing (a library's final flush unchecked), so it counts as failed.
void check_not_full(const AtomicFile& to) {
    if (file_system_full(to.temp_path())) fail(to.path(), kNoSpace);
}

// Writes the temporary of `to` with stdio; `body` does the writing and returns false
// on a short write.
void write_file(const AtomicFile& to, const std::function<bool(std::FILE*)>& body) {
    std::FILE* f = std::fopen(to.temp_path().c_str(), "wb");
    if (!f) fail_io(to, std::strerror(errno), errno);
    bool ok = body(f);
    int err = ok ? 0 : errno;
    if (std::fclose(f) != 0 && ok) {  // a full disk may only show at the final flush
        ok = false;
        err = errno;
    }
    if (!ok) fail_io(to, err ? std::strerror(err) : "short write", err);
    check_not_full(to);
}

void check_layer(const std::string& path, const std::vector<float>& v, size_t want,
                 const char* name) {
    if (v.size() != want)
        fail(path, fmt::format("frame layer {} has {} values, expected {}", name,
                               v.size(), want));
}

// Writes one image to the temporary of `to`.
void write_image(const AtomicFile& to, const char* format, const ImageDesc& desc,
                 const void* pixels) {
    const ImageStatus s = image_io().write(to.temp_path(), format, desc, pixels);
    if (s.failure == ImageStatus::Failure::format) fail(to.path(), s.message);
    if (!s) fail_io(to, s.message);
    check_not_full(to);
}

// A matrix as the image library takes it: 16 floats, row by row.
std::array<float, 16> flat(const Matrix44& m) {
    std::array<float, 16> out{};
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) out[4 * r + c] = m[r][c];
    return out;
}

}  // namespace

// ---- Paths ----

namespace {

bool ends_with_nocase(const std::string& s, std::string_view ext) {
    return s.size() > ext.size() &&
           std::equal(ext.rbegin(), ext.rend(), s.rbegin(), [](char a, char b) {
               return a == std::tolower(static_cast<unsigned char>(b));
           });
}

struct Extension {
    std::string_view ext;
    ImageFormat format;
};
constexpr Extension kExtensions[] = {{".exr", ImageFormat::exr},
                                     {".png", ImageFormat::png},
                                     {".jpg", ImageFormat::jpeg},
                                     {".jpeg", ImageFormat::jpeg}};

const Extension* extension_of(const std::string& path) {
    for (const Extension& e : kExtensions)
        if (ends_with_nocase(path, e.ext)) return &e;
    return nullptr;
}

OutputPaths paths_of_stem(const std::string& stem) {
    return {stem + ".exr", stem + ".png", stem + ".stats.json", stem + ".photons.ply",
            stem + ".profile.json"};
}

}  // namespace

ImageFormat image_format(const std::string& path) {
    if (const Extension* e = extension_of(path)) return e->format;
    throw OutputError(fmt::format(
        "cannot write {}: unknown image extension (expected .exr, .png, .jpg or .jpeg)",
        path));
}

OutputPaths OutputPaths::from_image(const std::string& image_path) {
    const ImageFormat format = image_format(image_path);
    const size_t ext = extension_of(image_path)->ext.size();
    OutputPaths p = paths_of_stem(image_path.substr(0, image_path.size() - ext));
    if (format == ImageFormat::exr) p.exr = image_path;  // as given, e.g. X.EXR
    if (format == ImageFormat::png) p.png = image_path;
    return p;
}

OutputPaths OutputPaths::from_exr(const std::string& exr_path) {
    if (ends_with_nocase(exr_path, ".exr")) {
        OutputPaths p = paths_of_stem(exr_path.substr(0, exr_path.size() - 4));
        p.exr = exr_path;
        return p;
    }
    return paths_of_stem(exr_path);
}

void check_destination(const std::string& path) {
    if (path.empty()) throw OutputError("cannot write an output with an empty name");
    std::error_code ec;
    const fs::file_status st = fs::status(path, ec);  // through symbolic links
    if (fs::is_directory(st))
        throw OutputError(fmt::format("cannot write {}: is a folder", path));
    if (fs::exists(st) && !fs::is_regular_file(st))
        throw OutputError(fmt::format(
            "cannot write {}: not a regular file (a device, FIFO or socket)", path));
}

void check_writable(const std::string& path) {
    check_destination(path);
    fs::path folder = fs::path(path).parent_path();
    if (folder.empty()) folder = ".";
    const std::string name = folder.string();
    std::error_code ec;
    fs::file_status st = fs::status(folder, ec);
    if (!fs::exists(st))
        throw OutputError(fmt::format("cannot write to {}: no such folder", name));
    if (!fs::is_directory(st))
        throw OutputError(fmt::format("cannot write to {}: not a folder", name));
    // Permissions alone do not tell (root, read-only mounts): create and remove a file,
    // under the temporaries' pattern so that a kill here leaves nothing unexplained.
    const std::string probe = temporary_name(path);
    int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0600);
    if (fd < 0)
        throw OutputError(
            fmt::format("cannot write to {}: {}", name, std::strerror(errno)));
    ::close(fd);
    ::unlink(probe.c_str());
}

// ---- Images ----

void write_exr(const AtomicFile& to, const Frame& frame, const ExrContents& contents) {
    const std::string& path = to.path();
    if (frame.width <= 0 || frame.height <= 0)
        throw OutputError(fmt::format("cannot write {}: empty frame", path));
    if (contents.layers.empty()) fail(path, "no layers chosen");
    const size_t n = static_cast<size_t>(frame.width) * frame.height;
    for (const FrameLayer* layer : contents.layers)
        check_layer(path, frame.*layer->data, layer->channels * n, layer->name);

    const std::vector<std::string> names = exr_channel_names(contents.layers);
    const int nch = static_cast<int>(names.size());
    std::vector<float> pixels(n * nch);
    for (size_t i = 0; i < n; ++i) {
        float* px = &pixels[i * nch];
        for (const FrameLayer* layer : contents.layers)
            for (int k = 0; k < layer->channels; ++k)
                *px++ = (frame.*layer->data)[layer->channels * i + k];
    }

    ImageDesc desc{frame.width, frame.height, names, false, contents.strings, {}};
    // Lossless and chosen for speed: RLE writes a Cornell EXR in 0.06 s against ZIP's
    // 0.10 s, at 1.5x its size (docs/PERFORMANCE.md, "Where the time goes").
    desc.strings.insert(desc.strings.begin(), {"compression", "rle"});
    if (contents.camera) {
        desc.matrices = {{"worldToCamera", flat(world_to_camera(*contents.camera))},
                         {"worldToNDC", flat(world_to_ndc(*contents.camera))}};
    }
    write_image(to, "exr", desc, pixels.data());
}

void write_preview(const AtomicFile& to, ImageFormat format, const Frame& frame,
                   float exposure) {
    const std::string& path = to.path();
    if (format == ImageFormat::exr) fail(path, "a preview is PNG or JPEG");
    if (frame.width <= 0 || frame.height <= 0)
        throw OutputError(fmt::format("cannot write {}: empty frame", path));
    const size_t n = static_cast<size_t>(frame.width) * frame.height;
    check_layer(path, frame.beauty, 3 * n, "beauty");
    const float scale = std::exp2(exposure);
    std::vector<uint8_t> pixels(3 * n);
    for (size_t i = 0; i < 3 * n; ++i) {
        pixels[i] = to_byte(linear_to_srgb(frame.beauty[i] * scale));
    }
    ImageDesc desc{frame.width, frame.height, {"R", "G", "B"}, true, {}, {}};
    desc.strings.push_back({"oiio:ColorSpace", "sRGB"});
    if (format == ImageFormat::jpeg) desc.strings.push_back({"compression", "jpeg:95"});
    write_image(to, format == ImageFormat::png ? "png" : "jpeg", desc, pixels.data());
}

// ---- JSON and the photon dump ----

void write_json(const AtomicFile& to, const nlohmann::json& value) {
    std::string text;
    try {
        text = value.dump(2) + "\n";
    } catch (const nlohmann::json::exception& e) {
        fail(to.path(), e.what());
    }
    write_file(to, [&](std::FILE* f) {
        return std::fwrite(text.data(), 1, text.size(), f) == text.size();
    });
}

void write_photon_dump(const AtomicFile& to, const std::vector<abi::Photon>& caustic,
                       const std::vector<abi::Photon>& global) {
    const std::string header = ply_header(caustic.size(), global.size());
    write_file(to, [&](std::FILE* f) {
        return std::fwrite(header.data(), 1, header.size(), f) == header.size() &&
               write_photons(f, caustic) && write_photons(f, global);
    });
}

void read_photon_dump(const std::string& path, std::vector<abi::Photon>& caustic,
                      std::vector<abi::Photon>& global) {
    auto bad = [&](const std::string& why) {
        return OutputError(fmt::format("cannot read photon dump {}: {}", path, why));
    };
    std::FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) throw bad(std::strerror(errno));
    std::unique_ptr<std::FILE, int (*)(std::FILE*)> guard(f, std::fclose);

    std::error_code ec;
    const uintmax_t size = fs::file_size(path, ec);
    if (ec) throw bad(ec.message());
    std::string head(std::min<uintmax_t>(size, kMaxPlyHeader), '\0');
    if (std::fread(head.data(), 1, head.size(), f) != head.size())
        throw bad("short read");
    if (!head.starts_with("ply\n")) throw bad("not a PLY file");
    const size_t end = head.find("end_header\n");
    if (end == std::string::npos) throw bad("no end_header in its first 1024 bytes");
    head.resize(end + 11);
    const auto nc = header_count(head, "caustic"), ng = header_count(head, "global");
    if (!nc || !ng || head != ply_header(*nc, *ng))
        throw bad("not an apm-engine photon dump (unexpected PLY header)");
    const uint64_t want = head.size() + (*nc + *ng) * sizeof(abi::Photon);
    if (size != want)
        throw bad(fmt::format("size {} bytes does not match {} + {} photons ({} bytes)",
                              size, *nc, *ng, want));
    std::vector<abi::Photon> c(*nc), g(*ng);
    if (std::fseek(f, static_cast<long>(head.size()), SEEK_SET) != 0 ||
        !read_photons(f, c) || !read_photons(f, g))
        throw bad("short read");
    caustic = std::move(c);
    global = std::move(g);
}

}  // namespace apm
