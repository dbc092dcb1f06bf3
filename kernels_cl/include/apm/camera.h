// Pinhole camera: image-plane coordinates (pixels, y down) to a unit world direction.
#ifndef APM_CAMERA_H
#define APM_CAMERA_H

#include "apm/math.h"

APM_INLINE float3 Camera_Direction(__global const Camera* c, float x, float y) {
    float sx = 2.0f * x / (float)c->width - 1.0f;
    float sy = 1.0f - 2.0f * y / (float)c->height;
    return normalize(F3(c->forward) + sx * F3(c->right) + sy * F3(c->up));
}

#endif  // APM_CAMERA_H
