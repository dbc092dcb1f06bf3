#include "engine/output/metrics.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

#include "engine/output/image_io.h"
#include "engine/output/writers.h"

namespace apm {

RgbImage read_rgb(const std::string& path) {
    ImageDesc desc;
    std::vector<float> all;
    if (const ImageStatus s = image_io().read(path, desc, all); !s)
        throw OutputError(fmt::format("cannot read {}: {}", path, s.message));
    std::vector<int> idx;
    for (const char* c : {"R", "G", "B"}) {
        auto it = std::find(desc.channels.begin(), desc.channels.end(), c);
        if (it == desc.channels.end())
            throw OutputError(fmt::format("{} has no R, G, B channels", path));
        idx.push_back(static_cast<int>(it - desc.channels.begin()));
    }
    const size_t nch = desc.channels.size(), n = size_t(desc.width) * desc.height;
    RgbImage img{desc.width, desc.height, {}};
    img.rgb.resize(n * 3);
    for (size_t p = 0; p < n; ++p)
        for (int c = 0; c < 3; ++c) img.rgb[3 * p + c] = all[p * nch + idx[c]];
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
