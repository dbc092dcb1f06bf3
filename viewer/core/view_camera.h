// The render's pinhole camera rebuilt from the stats JSON "settings" (camera
// position / look_at / up / fov, image size), with the same float arithmetic as the
// engine's compile stage (engine/render/compile.cpp) and the inverse of
// kernels_cl/include/apm/camera.h, so that photons land on the pixels the engine's
// photons.density layer counts them in.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "engine/scene/vec3.h"

namespace apm::viewer {

struct ViewCamera {
    Vec3 origin, forward, right, up;  // right, up scaled as abi::Camera's
    int width = 0, height = 0;

    static ViewCamera make(Vec3 position, Vec3 look_at, Vec3 up, float fov_deg, int width,
                           int height);
    // From stats["settings"]; nullopt (and `why`) when a key is missing or malformed.
    static std::optional<ViewCamera> from_settings(const nlohmann::json& settings,
                                                   std::string* why = nullptr);

    // Image-plane position (pixels, y down) of a world point; false when it is not in
    // front of the camera. Pixel (i, j) covers [i, i+1) x [j, j+1).
    bool project(Vec3 p, float& x, float& y) const;
    // The pixel a world point falls in, or -1 outside the image / behind the camera.
    int pixel_of(Vec3 p) const;
    // Unit direction through image-plane position (x, y): Camera_Direction.
    Vec3 direction(float x, float y) const;
};

}  // namespace apm::viewer
