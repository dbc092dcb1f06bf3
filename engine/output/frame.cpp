// Frame buffers: allocation of every layer.
#include "engine/output/frame.h"

#include <stdexcept>

#include "engine/output/layers.h"

namespace apm {

void Frame::resize(int w, int h) {
    if (w < 0 || h < 0) throw std::invalid_argument("Frame::resize: negative size");
    width = w;
    height = h;
    const size_t pixels = static_cast<size_t>(w) * static_cast<size_t>(h);
    for (const FrameLayer& layer : kFrameLayers)
        (this->*layer.data).assign(pixels * layer.channels, 0.0f);
}

void Frame::accumulate_mean(const Frame& pass, int n) {
    if (n <= 1) {
        *this = pass;
        return;
    }
    if (pass.width != width || pass.height != height)
        throw std::invalid_argument("Frame::accumulate_mean: the frames' sizes differ");
    // In double, so that the mean of many passes keeps float precision.
    const double w = 1.0 / n;
    for (const FrameLayer& layer : kFrameLayers) {
        std::vector<float>& mean = this->*layer.data;
        const std::vector<float>& add = pass.*layer.data;
        for (size_t i = 0; i < mean.size(); ++i)
            mean[i] = static_cast<float>(mean[i] + (double(add[i]) - mean[i]) * w);
    }
}

}  // namespace apm
