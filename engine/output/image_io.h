// Image files through OpenImageIO, in a shared object of its own that the engine loads
// only to write or read an image: OpenImageIO brings 260 shared libraries, 0.3-0.4 s to
// load, which every command that writes none (--help, info, a refused scene) would
// otherwise wait for. The OpenImageIO calls are engine/image_io/oiio_plugin.cpp.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace apm {

// An image's layout and metadata, as written or as read.
struct ImageDesc {
    int width = 0, height = 0;
    std::vector<std::string> channels;  // interleaved in this order, row by row
    bool bytes = false;                 // 8-bit samples, else 32-bit float
    std::vector<std::pair<std::string, std::string>> strings;  // e.g. compression
    std::vector<std::pair<std::string, std::array<float, 16>>> matrices;  // row-major
};

// A call's outcome: `format` where the file type is unknown to the library, `io` where
// opening, writing or closing the file failed (the caller asks whether the disk is full).
struct ImageStatus {
    enum class Failure { none, format, io } failure = Failure::none;
    std::string message;
    explicit operator bool() const { return failure == Failure::none; }
};

class ImageIo {
  public:
    virtual ~ImageIo() = default;
    // Writes `pixels` (desc's layout) to `path` as `format`: "exr", "png" or "jpeg".
    virtual ImageStatus write(const std::string& path, const char* format,
                              const ImageDesc& desc, const void* pixels) const = 0;
    // Reads the first subimage of `path`, every channel as float.
    virtual ImageStatus read(const std::string& path, ImageDesc& desc,
                             std::vector<float>& pixels) const = 0;
};

// The image library, loaded by the first call; throws OutputError when it cannot be.
const ImageIo& image_io();

}  // namespace apm
