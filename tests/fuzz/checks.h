// What every fuzz harness asserts besides "no crash, no leak, no hang": a rejected input
// gets one bounded `error:` line, and an accepted one only numbers the engine can handle.
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "engine/scene/scene.h"

namespace apm::fuzz {

// Generous: a message quotes at most a few values of kMaxEchoBytes each.
inline constexpr size_t kMaxMessageBytes = 1024;

[[noreturn]] inline void violated(const char* what, std::string_view detail) {
    std::fprintf(stderr, "fuzz check failed: %s: %.*s\n", what, int(detail.size()),
                 detail.data());
    std::abort();
}

inline void check_message(std::string_view message) {
    if (message.find_first_of("\r\n") != std::string_view::npos)
        violated("the message is not one line", message);
    if (message.size() > kMaxMessageBytes)
        violated("the message is too long", message.substr(0, 300));
}

inline void check_point(Vec3 p, double bound = kMaxCoordinate) {
    for (int a = 0; a < 3; ++a)
        if (!(std::fabs(p[a]) <= bound)) violated("a coordinate is out of bounds", "");
}

// An accepted scene holds only numbers the engine can handle.
inline void check_scene(const apm::Scene& s) {
    // Derived points (a box's far corner, a light's corner from its centre) may reach a
    // few times the bound.
    const double derived = 4 * kMaxCoordinate;
    check_point(s.camera.position);
    check_point(s.camera.look_at);
    for (const auto& x : s.spheres) {
        check_point(x.center);
        check_point(Vec3(x.radius));
    }
    for (const auto& q : s.quads) {
        check_point(q.corner, derived);
        check_point(q.edge1, derived);
        check_point(q.edge2, derived);
    }
    for (const auto& t : s.triangles) {
        check_point(t.v0);
        check_point(t.v1);
        check_point(t.v2);
    }
    for (const auto& l : s.area_lights) {
        check_point(l.corner, derived);
        check_point(l.edge1);
        check_point(l.edge2);
    }
    for (const auto& l : s.point_lights) check_point(l.position);
}

}  // namespace apm::fuzz
