#include "engine/accel/embree_scene.h"

#include <stdexcept>

namespace apm {

EmbreeScene::EmbreeScene(const std::vector<abi::Prim>& prims)
    : device_(rtcNewDevice(nullptr)), scene_(nullptr) {
    if (!device_) throw std::runtime_error("Embree: rtcNewDevice failed");
    scene_ = rtcNewScene(device_);
    for (const auto& p : prims) {
        RTCGeometry g;
        if (p.type == APM_PRIM_SPHERE) {
            // SPHERE_POINT is Embree's true ray-sphere intersector.
            g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_SPHERE_POINT);
            auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
                g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT4, 16, 1));
            v[0] = p.p0.x, v[1] = p.p0.y, v[2] = p.p0.z, v[3] = p.e1.x;
        } else {
            const bool quad = p.type == APM_PRIM_QUAD;
            g = rtcNewGeometry(
                device_, quad ? RTC_GEOMETRY_TYPE_QUAD : RTC_GEOMETRY_TYPE_TRIANGLE);
            const int nv = quad ? 4 : 3;
            auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
                g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, nv));
            // Quad: p0, p0+e1, p0+e1+e2, p0+e2; triangle: p0, p0+e1, p0+e2.
            const float c[4][3] = {{p.p0.x, p.p0.y, p.p0.z},
                                   {p.p0.x + p.e1.x, p.p0.y + p.e1.y, p.p0.z + p.e1.z},
                                   {p.p0.x + p.e1.x + p.e2.x, p.p0.y + p.e1.y + p.e2.y,
                                    p.p0.z + p.e1.z + p.e2.z},
                                   {p.p0.x + p.e2.x, p.p0.y + p.e2.y, p.p0.z + p.e2.z}};
            const int order[2][4] = {{0, 1, 3, 3}, {0, 1, 2, 3}};
            for (int i = 0; i < nv; ++i)
                for (int a = 0; a < 3; ++a) v[3 * i + a] = c[order[quad][i]][a];
            auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
                g, RTC_BUFFER_TYPE_INDEX, 0, quad ? RTC_FORMAT_UINT4 : RTC_FORMAT_UINT3,
                quad ? 16 : 12, 1));
            for (int i = 0; i < nv; ++i) idx[i] = i;
        }
        rtcCommitGeometry(g);
        rtcAttachGeometry(scene_, g);
        rtcReleaseGeometry(g);
    }
    rtcCommitScene(scene_);
}

EmbreeScene::~EmbreeScene() {
    rtcReleaseScene(scene_);
    rtcReleaseDevice(device_);
}

}  // namespace apm
