// Image error against a reference, for --target-relmse (the benchmarks' metrics are
// python/apm/metrics.py, with the same formula).
#pragma once

#include <string>
#include <vector>

namespace apm {

struct RgbImage {
    int width = 0, height = 0;
    std::vector<float> rgb;  // interleaved, row by row from the top-left pixel
};

// The beauty R, G, B channels of an image file (EXR, or any OpenImageIO reads); throws
// OutputError naming the file when it cannot be read or has no R, G, B.
RgbImage read_rgb(const std::string& path);

// relMSE = mean((x - r)^2 / (r^2 + 0.01)) over pixels and channels; the sizes must
// match (std::invalid_argument otherwise).
double relative_mse(const std::vector<float>& test, const std::vector<float>& ref);

}  // namespace apm
