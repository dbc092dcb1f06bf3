// Reports sizeof/offsetof of the shared structs as the device compiler lays them out,
// so that a test can compare them with the host's (tests/render_test_abi.cpp).
#include "apm/abi.h"

// clang-format off
#define APM_PROBE_STRUCTS(X)                                                          \
    X(Float3) X(Material) X(Prim) X(BvhNode) X(Light) X(Camera) X(Photon) X(EmitBatch) \
    X(CausticTarget) X(EyeParams) X(HitRecord) X(PhotonCell)
// clang-format on

__kernel void Abi_Probe(__global int* out) {
    int i = 0;
#define APM_PROBE_SIZE(T) out[i++] = (int)sizeof(T);
    APM_PROBE_STRUCTS(APM_PROBE_SIZE)
    // A few offsets that a float3 slip would move.
    out[i++] = (int)__builtin_offsetof(Material, type);
    out[i++] = (int)__builtin_offsetof(Prim, material);
    out[i++] = (int)__builtin_offsetof(Prim, n);
    out[i++] = (int)__builtin_offsetof(Light, radiance);
    out[i++] = (int)__builtin_offsetof(Photon, info);
    out[i++] = (int)__builtin_offsetof(HitRecord, wo);
    out[i++] = (int)__builtin_offsetof(EmitBatch, power_scale);
    out[i++] = (int)__builtin_offsetof(EyeParams, light_samples_y);
}
