// Screenshot PNGs through OpenImageIO (see png_io.h).
#include "viewer/core/png_io.h"

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <stdexcept>

namespace apm::viewer {

void write_png(const std::string& path, const Image8& image) {
    const size_t n = static_cast<size_t>(image.width) * image.height;
    if (n == 0 || image.rgba.size() != 4 * n)
        throw std::runtime_error(fmt::format("cannot write {}: empty image", path));
    std::vector<uint8_t> rgb(3 * n);
    for (size_t i = 0; i < n; ++i)
        for (int k = 0; k < 3; ++k) rgb[3 * i + k] = image.rgba[4 * i + k];
    auto out = OIIO::ImageOutput::create(path);
    if (!out)
        throw std::runtime_error(
            fmt::format("cannot write {}: {}", path, OIIO::geterror()));
    OIIO::ImageSpec spec(image.width, image.height, 3, OIIO::TypeDesc::UINT8);
    spec.attribute("oiio:ColorSpace", "sRGB");
    if (!out->open(path, spec) || !out->write_image(OIIO::TypeDesc::UINT8, rgb.data())) {
        std::string err = out->geterror();
        out->close();
        throw std::runtime_error(fmt::format("cannot write {}: {}", path, err));
    }
    if (!out->close())
        throw std::runtime_error(
            fmt::format("cannot write {}: {}", path, out->geterror()));
}

}  // namespace apm::viewer
