// The rendered image and its AOV layers (docs/OUTPUTS.md), in linear RGB.
#pragma once

#include <string>
#include <vector>

namespace apm {

struct Frame {
    int width = 0, height = 0;
    // RGB interleaved, width * height * 3, row-major from the top-left pixel.
    std::vector<float> beauty, direct, caustic, indirect;
    std::vector<float> variance;  // reference mode: the variance of each pixel's mean
    // One value per pixel.
    std::vector<float> refine_aa, refine_shade, refine_shadow, refine_highlight;
    std::vector<float> refine_indirect;  // 1 where the irradiance cache placed a record
    std::vector<float> photon_density;

    void resize(int w, int h);  // allocates every layer, zero-filled
    // This frame, the mean of n - 1 passes, becomes the mean of n with `pass` (every
    // layer; n = 1 copies it). Throws std::invalid_argument on a size mismatch.
    void accumulate_mean(const Frame& pass, int n);
};

}  // namespace apm
