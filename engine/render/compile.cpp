#include "engine/render/compile.h"

#include <cmath>

#include "engine/render/camera.h"

namespace apm {

namespace {

abi::Float3 f3(Vec3 v) { return {v.x, v.y, v.z}; }

abi::Prim planar(int type, Vec3 p0, Vec3 e1, Vec3 e2, int material, int object) {
    abi::Prim p{};
    p.type = type;
    p.p0 = f3(p0);
    p.e1 = f3(e1);
    p.e2 = f3(e2);
    p.n = f3(normalize(cross(e1, e2)));
    p.material = material;
    p.object = object;
    return p;
}

abi::Material to_abi(const MaterialSpec& m) {
    abi::Material out{};
    out.light = -1;
    switch (m.type) {
        case MaterialType::Diffuse:
            out.type = APM_MAT_DIFFUSE;
            out.color0 = f3(m.albedo);
            break;
        case MaterialType::Mirror:
            out.type = APM_MAT_MIRROR;
            out.color0 = f3(m.reflectance);
            break;
        case MaterialType::Dielectric:
            out.type = APM_MAT_DIELECTRIC;
            out.color0 = f3(m.tint);
            out.ior = m.ior;
            break;
        case MaterialType::Phong:
            out.type = APM_MAT_PHONG;
            out.color0 = f3(m.kd);
            out.color1 = f3(m.ks);
            out.exponent = m.exponent;
            break;
    }
    return out;
}

}  // namespace

Vec3 light_power(const abi::Light& l) {
    return to_vec3(l.radiance) * abi::Light_PowerScale(l.type, l.area);
}

CompiledScene compile_scene(const Scene& scene, Profile* profile) {
    CompiledScene out;
    for (const auto& m : scene.materials) out.materials.push_back(to_abi(m));

    std::vector<abi::Prim> prims;
    for (const auto& s : scene.spheres) {
        abi::Prim p{};
        p.type = APM_PRIM_SPHERE;
        p.p0 = f3(s.center);
        p.e1 = {s.radius, s.radius * s.radius, 0};
        p.material = scene.objects[s.object].material;
        p.object = s.object;
        prims.push_back(p);
    }
    for (const auto& q : scene.quads)
        prims.push_back(planar(APM_PRIM_QUAD, q.corner, q.edge1, q.edge2,
                               scene.objects[q.object].material, q.object));
    for (const auto& t : scene.triangles)
        prims.push_back(planar(APM_PRIM_TRIANGLE, t.v0, t.v1 - t.v0, t.v2 - t.v0,
                               scene.objects[t.object].material, t.object));

    // Area lights are geometry too (visible, and absorbing photons), each with its own
    // emitter material; their object ids follow the shapes'.
    int next_object = static_cast<int>(scene.objects.size());
    for (const auto& a : scene.area_lights) {
        abi::Light l{};
        l.type = APM_LIGHT_AREA;
        l.p0 = f3(a.corner);
        l.e1 = f3(a.edge1);
        l.e2 = f3(a.edge2);
        Vec3 n = cross(a.edge1, a.edge2);
        l.area = length(n);
        l.n = f3(n / l.area);
        l.radiance = f3(a.radiance);
        abi::Material m{};
        m.type = APM_MAT_EMITTER;
        m.color0 = f3(a.radiance);
        m.light = static_cast<int>(out.lights.size());
        out.materials.push_back(m);
        prims.push_back(planar(APM_PRIM_QUAD, a.corner, a.edge1, a.edge2,
                               static_cast<int>(out.materials.size()) - 1,
                               next_object++));
        l.prim = static_cast<int>(prims.size()) - 1;  // input index; remapped below
        out.lights.push_back(l);
    }
    for (const auto& p : scene.point_lights) {
        abi::Light l{};
        l.type = APM_LIGHT_POINT;
        l.p0 = f3(p.position);
        l.radiance = f3(p.intensity);
        l.prim = -1;
        out.lights.push_back(l);
    }
    for (auto& l : out.lights) l.power_lum = luminance(light_power(l));

    // Caustic targets: the bounding sphere of each specular object's primitives.
    std::vector<Vec3> lo(scene.objects.size(), Vec3(INFINITY)),
        hi(scene.objects.size(), Vec3(-INFINITY));
    for (const auto& p : prims) {
        float a[3], b[3];
        prim_bounds(p, a, b);
        if (p.object < static_cast<int>(scene.objects.size())) {
            lo[p.object] = vmin(lo[p.object], Vec3(a[0], a[1], a[2]));
            hi[p.object] = vmax(hi[p.object], Vec3(b[0], b[1], b[2]));
        }
    }
    for (size_t o = 0; o < scene.objects.size(); ++o) {
        if (!scene.materials[scene.objects[o].material].is_specular()) continue;
        abi::CausticTarget t{};
        const char* kind = scene.objects[o].kind.c_str();
        if (std::string(kind) == "sphere") {
            // The analytic sphere is its own tightest bound.
            for (const auto& s : scene.spheres)
                if (s.object == static_cast<int>(o))
                    t.center = f3(s.center), t.radius = s.radius;
        } else {
            t.center = f3((lo[o] + hi[o]) * 0.5f);
            t.radius = 0.5f * length(hi[o] - lo[o]);
        }
        out.caustic_targets.push_back(t);
    }

    out.camera = make_camera(scene.camera, scene.width, scene.height);

    const StageTimer bvh(profile, "bvh");
    out.bvh = build_bvh(prims);
    out.prims = reorder(prims, out.bvh);
    out.bvh_seconds = bvh.stop();
    // The lights' primitive indices in leaf order.
    std::vector<int> where(prims.size());
    for (size_t i = 0; i < out.bvh.order.size(); ++i) where[out.bvh.order[i]] = int(i);
    for (auto& l : out.lights)
        if (l.prim >= 0) l.prim = where[l.prim];
    return out;
}

}  // namespace apm
