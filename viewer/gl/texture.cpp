// OpenGL texture upload of the composite (GL 1.1 calls only: no loader needed).
#include "viewer/gl/texture.h"

#include <GL/gl.h>

#include <cstdint>

namespace apm::viewer {

GlTexture::~GlTexture() {
    if (tex_) glDeleteTextures(1, &tex_);
}

void GlTexture::upload(const Image8& image) {
    if (!tex_) glGenTextures(1, &tex_);
    glBindTexture(GL_TEXTURE_2D, tex_);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, image.width, image.height, 0, GL_RGBA,
                 GL_UNSIGNED_BYTE, image.rgba.data());
    width_ = image.width;
    height_ = image.height;
}

ImTextureID GlTexture::id() const {
    return reinterpret_cast<ImTextureID>(static_cast<intptr_t>(tex_));
}

}  // namespace apm::viewer
