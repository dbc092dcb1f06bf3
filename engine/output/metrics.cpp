#include "engine/output/metrics.h"

#include <OpenImageIO/imageio.h>
#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

#include "engine/output/writers.h"

namespace apm {

RgbImage read_rgb(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw OutputError(fmt::format("cannot read {}: {}", path, OIIO::geterror()));
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<int> idx;
    for (const char* c : {"R", "G", "B"}) {
        auto it = std::find(spec.channelnames.begin(), spec.channelnames.end(), c);
        if (it == spec.channelnames.end())
            throw OutputError(fmt::format("{} has no R, G, B channels", path));
        idx.push_back(static_cast<int>(it - spec.channelnames.begin()));
    }
    std::vector<float> all(size_t(spec.width) * spec.height * spec.nchannels);
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, all.data()))
        throw OutputError(fmt::format("cannot read {}: {}", path, in->geterror()));
    RgbImage img{spec.width, spec.height, {}};
    img.rgb.resize(size_t(spec.width) * spec.height * 3);
    for (size_t p = 0; p < size_t(spec.width) * spec.height; ++p)
        for (int c = 0; c < 3; ++c) img.rgb[3 * p + c] = all[p * spec.nchannels + idx[c]];
    return img;
}

double relative_mse(const std::vector<float>& test, const std::vector<float>& ref) {
    if (test.size() != ref.size() || test.empty())
        throw std::invalid_argument("relative_mse: the images' sizes differ");
    double sum = 0;
    for (size_t i = 0; i < test.size(); ++i) {
        const double d = double(test[i]) - ref[i];
        sum += d * d / (double(ref[i]) * ref[i] + 0.01);
    }
    return sum / static_cast<double>(test.size());
}

}  // namespace apm
