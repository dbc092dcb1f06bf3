// The composite image as an OpenGL texture for ImGui::Image / AddImage.
#pragma once

#include <imgui.h>

#include "viewer/core/composite.h"

namespace apm::viewer {

class GlTexture {
  public:
    GlTexture() = default;
    ~GlTexture();
    GlTexture(const GlTexture&) = delete;
    GlTexture& operator=(const GlTexture&) = delete;

    // (Re)uploads the image; nearest filtering, so that zoomed pixels stay square.
    void upload(const Image8& image);
    ImTextureID id() const;
    int width() const { return width_; }
    int height() const { return height_; }

  private:
    unsigned int tex_ = 0;
    int width_ = 0, height_ = 0;
};

}  // namespace apm::viewer
