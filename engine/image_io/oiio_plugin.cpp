// The image library's calls (engine/output/image_io.h): a shared object of its own, so
// that the engine loads OpenImageIO only when it writes or reads an image.
#include <OpenImageIO/imageio.h>

#include <memory>

#include "engine/output/image_io.h"

namespace apm {
namespace {

class OiioImageIo final : public ImageIo {
  public:
    ImageStatus write(const std::string& path, const char* format, const ImageDesc& desc,
                      const void* pixels) const override {
        using Failure = ImageStatus::Failure;
        const OIIO::TypeDesc type =
            desc.bytes ? OIIO::TypeDesc::UINT8 : OIIO::TypeDesc::FLOAT;
        OIIO::ImageSpec spec(desc.width, desc.height,
                             static_cast<int>(desc.channels.size()), type);
        spec.channelnames = desc.channels;
        spec.alpha_channel = -1;
        for (const auto& [name, value] : desc.strings) spec.attribute(name, value);
        for (const auto& [name, m] : desc.matrices)
            spec.attribute(name, OIIO::TypeDesc::TypeMatrix44, m.data());
        // The format is named explicitly: a temporary's name has no image extension.
        auto out = OIIO::ImageOutput::create(format);
        if (!out) return {Failure::format, OIIO::geterror()};
        if (!out->open(path, spec)) return {Failure::io, out->geterror()};
        if (!out->write_image(type, pixels)) {
            std::string err = out->geterror();
            out->close();
            return {Failure::io, err};
        }
        if (!out->close()) return {Failure::io, out->geterror()};
        return {};
    }

    ImageStatus read(const std::string& path, ImageDesc& desc,
                     std::vector<float>& pixels) const override {
        using Failure = ImageStatus::Failure;
        auto in = OIIO::ImageInput::open(path);
        if (!in) return {Failure::io, OIIO::geterror()};
        const OIIO::ImageSpec& spec = in->spec();
        desc = ImageDesc{};
        desc.width = spec.width;
        desc.height = spec.height;
        desc.channels = spec.channelnames;
        pixels.resize(size_t(spec.width) * spec.height * spec.nchannels);
        if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT,
                            pixels.data()))
            return {Failure::io, in->geterror()};
        return {};
    }
};

}  // namespace
}  // namespace apm

// The loader's entry point (engine/output/image_io.cpp).
extern "C" __attribute__((visibility("default"))) const apm::ImageIo* apm_image_io() {
    static const apm::OiioImageIo io;
    return &io;
}
