// Component-wise comparison of engine vectors in GoogleTest (the scene tests).
#pragma once

#include <gtest/gtest.h>

#include "engine/scene/scene.h"

namespace apm::test {

inline void expect_vec(Vec3 got, Vec3 want, float tol = 1e-6f) {
    EXPECT_NEAR(got.x, want.x, tol);
    EXPECT_NEAR(got.y, want.y, tol);
    EXPECT_NEAR(got.z, want.z, tol);
}

}  // namespace apm::test
