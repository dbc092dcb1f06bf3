// Closed forms for area lights.
#ifndef APM_LIGHT_H
#define APM_LIGHT_H

#include "apm/math.h"

// The unoccluded form factor of parallelogram p0 + u e1 + v e2 seen from x with normal
// n, the integral of cos_x cos_l / d^2 over the light, by Lambert's contour formula
// (1/2) sum_i theta_i n . unit(v_i x v_i+1). Exact when the whole light is above x's
// horizon (the adaptive shade test guarantees it where it is used); the m-sample
// estimate of shade.cl converges to the same value, so the adaptive centre-only
// evaluation and the oversampled one estimate the same integral.
APM_INLINE float Light_FormFactor(float3 x, float3 n, float3 p0, float3 e1, float3 e2) {
    float3 v[4] = {normalize(p0 - x), normalize(p0 + e1 - x), normalize(p0 + e1 + e2 - x),
                   normalize(p0 + e2 - x)};
    float sum = 0.0f;
    for (int i = 0; i < 4; ++i) {
        float3 a = v[i], b = v[(i + 1) & 3];
        float3 c = cross(a, b);
        float len = length(c);
        if (len < 1e-12f) continue;
        float theta = atan2(len, dot(a, b));
        sum += theta * dot(n, c) / len;
    }
    return 0.5f * APM_INV_PI * fabs(sum);
}

#endif  // APM_LIGHT_H
