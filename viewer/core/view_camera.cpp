// Camera reconstruction and projection (see view_camera.h).
#include "viewer/core/view_camera.h"

#include <cmath>
#include <numbers>

namespace apm::viewer {

namespace {

bool read_vec(const nlohmann::json& j, const char* key, Vec3& out) {
    auto it = j.find(key);
    if (it == j.end() || !it->is_array() || it->size() != 3) return false;
    for (int i = 0; i < 3; ++i) {
        if (!(*it)[i].is_number()) return false;
        out[i] = (*it)[i].get<float>();
    }
    return true;
}

}  // namespace

ViewCamera ViewCamera::make(Vec3 position, Vec3 look_at, Vec3 up, float fov_deg,
                            int width, int height) {
    // Same operations, in the same order and precision, as compile_scene().
    ViewCamera c;
    Vec3 fwd = normalize(look_at - position);
    Vec3 right = normalize(cross(fwd, up));
    Vec3 u = cross(right, fwd);
    float th = std::tan(0.5f * fov_deg * std::numbers::pi_v<float> / 180.0f);
    float aspect = static_cast<float>(width) / static_cast<float>(height);
    c.origin = position;
    c.forward = fwd;
    c.right = right * (th * aspect);
    c.up = u * th;
    c.width = width;
    c.height = height;
    return c;
}

std::optional<ViewCamera> ViewCamera::from_settings(const nlohmann::json& settings,
                                                    std::string* why) {
    auto fail = [&](const char* what) -> std::optional<ViewCamera> {
        if (why) *why = what;
        return std::nullopt;
    };
    if (!settings.is_object()) return fail("no settings in the stats");
    auto cam = settings.find("camera");
    auto img = settings.find("image");
    if (cam == settings.end() || !cam->is_object()) return fail("no settings.camera");
    if (img == settings.end() || !img->is_object()) return fail("no settings.image");
    Vec3 pos, at, up;
    if (!read_vec(*cam, "position", pos) || !read_vec(*cam, "look_at", at) ||
        !read_vec(*cam, "up", up))
        return fail("settings.camera lacks position, look_at or up");
    auto fov = cam->find("fov");
    auto w = img->find("width");
    auto h = img->find("height");
    if (fov == cam->end() || !fov->is_number()) return fail("settings.camera lacks fov");
    if (w == img->end() || h == img->end() || !w->is_number_integer() ||
        !h->is_number_integer() || w->get<int>() <= 0 || h->get<int>() <= 0)
        return fail("settings.image lacks width or height");
    return make(pos, at, up, fov->get<float>(), w->get<int>(), h->get<int>());
}

bool ViewCamera::project(Vec3 p, float& x, float& y) const {
    // The engine's photon_density() (engine/render/renderer.cpp), step for step.
    Vec3 d = p - origin;
    float z = dot(d, forward);
    if (z <= 0) return false;
    float r2 = dot(right, right), u2 = dot(up, up);
    float sx = dot(d, right) / (z * r2), sy = dot(d, up) / (z * u2);
    x = (sx + 1) * 0.5f * width;
    y = (1 - sy) * 0.5f * height;
    return true;
}

int ViewCamera::pixel_of(Vec3 p) const {
    float fx, fy;
    if (!project(p, fx, fy)) return -1;
    int x = static_cast<int>(std::floor(fx));
    int y = static_cast<int>(std::floor(fy));
    if (x < 0 || y < 0 || x >= width || y >= height) return -1;
    return y * width + x;
}

Vec3 ViewCamera::direction(float x, float y) const {
    float sx = 2.0f * x / static_cast<float>(width) - 1.0f;
    float sy = 1.0f - 2.0f * y / static_cast<float>(height);
    return normalize(forward + sx * right + sy * up);
}

}  // namespace apm::viewer
