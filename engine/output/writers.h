// Everything a render writes, each file written to a temporary name beside its
// destination and renamed into place only when complete (never a truncated file); a
// render's files together go through an OutputSet (output_set.h).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "apm/abi.h"
#include "engine/output/frame.h"
#include "engine/output/layers.h"

namespace apm {

class OutputError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

// The image formats `-o` accepts, chosen by its extension (docs/OUTPUTS.md).
enum class ImageFormat { exr, png, jpeg };

// The format of `path` by its extension (.exr, .png, .jpg, .jpeg, any case); throws
// OutputError naming the accepted extensions for any other.
ImageFormat image_format(const std::string& path);

// The files of one render named from its image: OUT.exr (or .png, .jpg) ->
// OUT.stats.json, OUT.photons.ply, OUT.profile.json; `exr` and `png` are OUT.exr and
// OUT.png (the viewer's names).
struct OutputPaths {
    std::string exr, png, stats, photons, profile;
    // Any accepted image name; throws OutputError as image_format does.
    static OutputPaths from_image(const std::string& image_path);
    // The viewer's: a name without .exr gets it appended (run.v2 -> run.v2.exr).
    static OutputPaths from_exr(const std::string& exr_path);
};

// Throws OutputError unless `path` can be a destination: not empty, and not an
// existing folder, device, FIFO or socket (only a regular file is replaced).
void check_destination(const std::string& path);
// check_destination, and throws OutputError if the folder of `path` does not exist or
// is not writable, so that a render fails before doing any work (leaves nothing
// behind).
void check_writable(const std::string& path);

// A file written under a temporary name (temporary_name, output_set.h) and renamed
// onto its path by commit(); destroyed uncommitted, it removes the temporary. Until
// then a signal handler can remove it too (remove_registered_temporaries).
class AtomicFile {
  public:
    explicit AtomicFile(std::string path);
    ~AtomicFile();
    AtomicFile(const AtomicFile&) = delete;
    AtomicFile& operator=(const AtomicFile&) = delete;
    const std::string& path() const { return path_; }
    const std::string& temp_path() const { return temp_; }
    void commit();

  private:
    std::string path_, temp_;
    int slot_ = -1;  // in the signal handler's registry
    bool committed_ = false;
};

// Each writer below writes the temporary of an AtomicFile (its messages name the
// destination); the overload taking a path writes that file alone, atomically. A
// failed write says "no space left on device" when the file system is full.
template <typename Write>
void write_atomically(const std::string& path, Write write) {
    AtomicFile file(path);
    write(file);
    file.commit();
}

// What an EXR holds besides the pixels: the layers to write (kFrameLayers order) and
// header attributes (docs/OUTPUTS.md, "Header").
struct ExrContents {
    std::vector<const FrameLayer*> layers = all_layers();
    std::vector<std::pair<std::string, std::string>> strings;  // e.g. apm:version
    std::optional<abi::Camera> camera;  // -> worldToCamera, worldToNDC
};

// Multi-layer EXR, 32-bit float: the chosen channels of kFrameLayers
// (engine/output/layers.h).
void write_exr(const AtomicFile& to, const Frame& frame,
               const ExrContents& contents = {});
inline void write_exr(const std::string& path, const Frame& frame,
                      const ExrContents& contents = {}) {
    write_atomically(path, [&](const AtomicFile& f) { write_exr(f, frame, contents); });
}
// Tone-mapped 8-bit sRGB image of the beauty layer (scaled by 2^exposure, clamped), as
// PNG or JPEG (quality 95).
void write_preview(const AtomicFile& to, ImageFormat format, const Frame& frame,
                   float exposure);
inline void write_preview(const std::string& path, ImageFormat format, const Frame& frame,
                          float exposure) {
    write_atomically(
        path, [&](const AtomicFile& f) { write_preview(f, format, frame, exposure); });
}
inline void write_png_preview(const std::string& path, const Frame& frame,
                              float exposure) {
    write_preview(path, ImageFormat::png, frame, exposure);
}
void write_json(const AtomicFile& to, const nlohmann::json& value);
inline void write_json(const std::string& path, const nlohmann::json& value) {
    write_atomically(path, [&](const AtomicFile& f) { write_json(f, value); });
}
// The photon dump (docs/OUTPUTS.md): a binary little-endian PLY point cloud, one
// vertex per photon (x y z, normal_oct, power_r power_g power_b, info: the abi::Photon
// record), the caustic map's first; header comments give the two maps' counts.
void write_photon_dump(const AtomicFile& to, const std::vector<abi::Photon>& caustic,
                       const std::vector<abi::Photon>& global);
inline void write_photon_dump(const std::string& path,
                              const std::vector<abi::Photon>& caustic,
                              const std::vector<abi::Photon>& global) {
    write_atomically(path,
                     [&](const AtomicFile& f) { write_photon_dump(f, caustic, global); });
}
// Reads a dump this engine wrote (the viewer, the tests); throws OutputError on any
// other file.
void read_photon_dump(const std::string& path, std::vector<abi::Photon>& caustic,
                      std::vector<abi::Photon>& global);

}  // namespace apm
