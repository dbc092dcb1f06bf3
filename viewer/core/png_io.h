// Writing the viewer's screenshots (8-bit sRGB PNG through OpenImageIO).
#pragma once

#include <string>

#include "viewer/core/composite.h"

namespace apm::viewer {

// Writes the RGB of an RGBA image; throws std::runtime_error on failure.
void write_png(const std::string& path, const Image8& image);

}  // namespace apm::viewer
