// Frame buffers: allocation of every layer.
#include "engine/output/frame.h"

#include <stdexcept>

namespace apm {

void Frame::resize(int w, int h) {
    if (w < 0 || h < 0) throw std::invalid_argument("Frame::resize: negative size");
    width = w;
    height = h;
    const size_t pixels = static_cast<size_t>(w) * static_cast<size_t>(h);
    for (std::vector<float>* rgb : {&beauty, &direct, &caustic, &indirect})
        rgb->assign(pixels * 3, 0.0f);
    for (std::vector<float>* one :
         {&refine_aa, &refine_shade, &refine_shadow, &refine_highlight, &photon_density})
        one->assign(pixels, 0.0f);
}

}  // namespace apm
