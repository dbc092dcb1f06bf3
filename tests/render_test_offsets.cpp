// Robust ray origins (kernels_cl/include/apm/ray_offset.h) in a whole render: an object
// far from the rest of the scene must not change how rays leave surfaces elsewhere. A
// scene-wide epsilon scaled to the scene's extent did: one sphere at z = 1e6 made it ~5
// units in a 3-unit room, and the image went black.
#include <gtest/gtest.h>

#include <numeric>
#include <string>

#include "engine/render/renderer.h"
#include "tests/support/files.h"
#include "tests/support/render.h"

namespace apm {
namespace {

using namespace apm::test;

// Small and cheap: the room's light transport, not its quality.
const std::vector<Override> kSmall = {{"image.width", "40"},
                                      {"image.height", "60"},
                                      {"adaptive.global", "20000"},
                                      {"adaptive.caustic", "2000"},
                                      {"sampling.light_samples", "4"}};

double relative_mse(const std::vector<float>& x, const std::vector<float>& r) {
    double sum = 0;
    for (size_t i = 0; i < r.size(); ++i) {
        const double d = x[i] - r[i];
        sum += d * d / (double(r[i]) * r[i] + 0.01);
    }
    return sum / r.size();
}

double mean(const std::vector<float>& v) {
    return std::accumulate(v.begin(), v.end(), 0.0) / v.size();
}

TEST(RayOffsets, AFarSphereChangesNothingInTheRoom) {
    const std::string room =
        read_file(std::string(APM_SOURCE_DIR) + "/scenes/cornell.yaml");
    const std::string shapes = "shapes:\n";
    const size_t at = room.find(shapes);
    ASSERT_NE(at, std::string::npos);
    // Behind the camera, outside the closed room: no ray of the room can reach it.
    std::string far = room;
    far.insert(at + shapes.size(),
               "  - {name: far sphere, type: sphere, center: [0, 1.5, 1e6], radius: 1, "
               "material: white}\n");
    TempDir dir;
    const std::string near_path = dir.write("cornell.yaml", room);
    const std::string far_path = dir.write("cornell_far.yaml", far);

    RenderResult base = render_file(near_path, kSmall);
    RenderResult reseeded = render_file(near_path, concat(kSmall, {{"seed", "2"}}));
    RenderResult with_far = render_file(far_path, kSmall);

    const double lum = mean(base.frame.beauty);
    ASSERT_GT(lum, 0.05) << "the room itself renders";
    EXPECT_NEAR(mean(with_far.frame.beauty), lum, 0.05 * lum) << "not black";
    // The far sphere changes no photon's random stream (it is neither a light nor a
    // caustic target), so the images should agree to well within seed-to-seed noise.
    const double noise = relative_mse(reseeded.frame.beauty, base.frame.beauty);
    const double diff = relative_mse(with_far.frame.beauty, base.frame.beauty);
    EXPECT_GT(noise, 0.0);
    EXPECT_LE(diff, 0.5 * noise) << "noise " << noise;
}

}  // namespace
}  // namespace apm
