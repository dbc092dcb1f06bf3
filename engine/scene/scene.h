// The validated, host-side description of a scene file (docs/SCENE_FORMAT.md).
// engine/render/compile.cpp turns it into the flat kernel arrays of
// kernels_cl/include/apm/abi.h.
#pragma once

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/scene/vec3.h"

namespace apm {

// What the loader accepts at most (docs/SCENE_FORMAT.md, "Limits").
// Every coordinate and length of the scene, mesh vertices after their transform included:
// beyond it single-precision hit points lose all accuracy, and Embree's BVH build fails.
inline constexpr double kMaxCoordinate = 1e7;
inline constexpr uint64_t kMaxInputFileBytes = uint64_t(1) << 30;  // scene and mesh files
inline constexpr int kMaxYamlDepth = 64;     // nested maps and lists
inline constexpr size_t kMaxEchoBytes = 80;  // of a value quoted in a message

// Any problem with the user's input. what() is the whole message after "error: ",
// e.g. "scenes/x.yaml:12:5: unknown key 'radus' in sphere".
class SceneError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

enum class MaterialType { Diffuse, Mirror, Dielectric, Phong };

struct MaterialSpec {
    std::string name;
    MaterialType type = MaterialType::Diffuse;
    Vec3 albedo{0.8f};       // diffuse
    Vec3 reflectance{1.0f};  // mirror
    float ior = 1.5f;        // dielectric
    Vec3 tint{1.0f};         // dielectric transmission tint
    Vec3 kd{0.5f};           // phong diffuse
    Vec3 ks{0.3f};           // phong specular
    float exponent = 50.0f;  // phong
    bool is_specular() const {
        return type == MaterialType::Mirror || type == MaterialType::Dielectric;
    }
};

// Every shape entry of the file is one object: its primitives share the object id
// (its index in Scene::objects), which is what path classifications compare.
struct Object {
    std::string kind;  // "sphere", "quad", "box", "mesh"
    std::string name;  // optional user name, else "<kind>#<index>"
    int material = 0;  // index into Scene::materials
};

struct Sphere {
    Vec3 center;
    float radius = 1;
    int object = 0;
};

struct Quad {  // parallelogram corner + u*edge1 + v*edge2; normal along cross(edge1,
               // edge2)
    Vec3 corner, edge1, edge2;
    int object = 0;
};

struct Triangle {
    Vec3 v0, v1, v2;
    int object = 0;
};

struct AreaLight {  // rectangle corner + u*edge1 + v*edge2, emitting along cross(edge1,
                    // edge2)
    Vec3 corner, edge1, edge2;
    Vec3 radiance{1.0f};
};

struct PointLight {
    Vec3 position;
    Vec3 intensity{1.0f};
};

struct CameraSpec {
    Vec3 position{0, 0, 5};
    Vec3 look_at{0, 0, 0};
    Vec3 up{0, 1, 0};
    float fov_deg = 40;  // vertical field of view
};

// Reference: the unbiased path tracer (engine/render/reference.h), the ground truth.
enum class Mode { Adaptive, Conventional, Reference };
// How the photon-mapping integrator estimates indirect light at a shading point:
// Direct reads the global photon map's density estimate there (the paper's choice);
// FinalGather traces gather rays to precomputed irradiance (docs/METHOD.md §9). Auto, the
// default, is the irradiance cache (final gather, cache on) in adaptive mode and Direct
// in conventional mode (the paper's pairing): the plan resolves it (make_plan).
enum class IndirectEstimator { Direct, FinalGather, Auto };
enum class PhotonFilter { None, Cone };
// What passes 2.. of a progressive render decide anew (docs/METHOD.md, "Progressive
// passes"): every adaptive decision at their own samples, or pass 1's decisions.
enum class PassDecisions { Repredict, Reuse };

struct PhotonSettings {
    int caustic = 25000;      // photons emitted for the caustic map
    int global = 500000;      // photons emitted for the global map
    int k = 100;              // nearest photons per radiance estimate
    float max_radius = 0.1f;  // search radius cap (scene units)
    PhotonFilter filter = PhotonFilter::Cone;
    float cone_k = 1.1f;   // cone filter constant (Jensen), >= 1
    int max_bounces = 16;  // photon path length cap (after Russian roulette)
};

struct SamplingSettings {
    int light_samples = 64;  // m stratified area-light samples (a perfect square)
    int aa = 4;              // n: n x n stratified sub-samples per pixel
    int max_specular_depth = 32;
    float min_throughput = 0.01f;  // eye specular branches below this: Russian roulette
    // Reference mode (the path tracer) only:
    int spp = 16;        // paths per pixel
    int max_depth = 64;  // scattering vertices per path at most (1: direct light only)
    int rr_depth = 3;    // vertices before Russian roulette starts
};

// The adaptive method (docs/METHOD.md §3-4). Used in adaptive mode only; each
// stage can be switched off alone, so that every row of the paper's Table 1 renders.
struct AdaptiveSettings {
    bool photons = true;  // step 1: AD photon tracing (else uniform, photons.* budgets)
    bool light = true;    // step 2.3-2.4: AD area-light sampling (else m samples)
    bool aa = true;       // step 2.1-2.2: AD anti-aliasing (else n x n everywhere)
    int order = 1;        // Taylor order of every prediction: 1 or 2
    int caustic = 5000;   // coarse caustic photon budget
    int global = 100000;  // coarse global photon budget
    int split = 2;        // a disagreeing photon cell splits into split x split
    int max_depth = 3;    // photon cell subdivision levels at most
    int max_cells = 1000000;  // children refinement adds to each photon map at most
    // Caustic cells also split where their photons are predicted to land further apart
    // than this many gather radii (photons.max_radius); 0: edges only.
    float caustic_spread = 0.0f;
    // The weak case (docs/METHOD.md §8): children refinement may add to each map, as a
    // multiple of its conventional budget (photons.*), and the levels in a row of
    // all-disagreeing children after which a cell stops refining (0: never).
    float caustic_budget = 4.0f;
    float global_budget = 0.15f;
    int stop_levels = 0;
    bool aa_midpoints = false;         // AA: predict at the 4 edge midpoints too
    float highlight_threshold = 0.1f;  // Phong lobe value, relative to its peak
};

// Progressive rendering (docs/METHOD.md, "Progressive passes"): probabilistic
// progressive photon mapping (Knaus & Zwicker 2011). A render is progressive when it
// has more than one pass or a time budget; every pass then estimates with a fixed,
// shrinking radius and no k-nearest cap.
struct ProgressiveSettings {
    int passes = 1;  // at most this many passes (with time > 0: unbounded when 1)
    float time = 0;  // seconds: stop after the pass that crosses it; 0 = no budget
    float alpha = 2.0f / 3.0f;  // r_i^2 = r_{i-1}^2 (i - 1 + alpha) / i
    float radius = 0;  // r_1 of both maps; 0 = each map's mean k-nearest radius, pass 1
    PassDecisions decisions = PassDecisions::Repredict;
    bool enabled() const { return passes > 1 || time > 0; }
};

// indirect: final_gather (docs/METHOD.md §9).
struct GatherSettings {
    int rays = 64;          // stratified cosine rays per shading point (a perfect square)
    int record_stride = 4;  // irradiance precomputed at every n-th global photon
    bool cache = false;     // the irradiance cache placed by the dual numbers
    int cache_spacing = 8;  // its coarse record grid, pixels
    float cache_threshold = 0.1f;  // a cell is split where its corner predictions
                                   // disagree by more than this fraction of E
};

struct OutputSettings {
    float exposure = 0;  // PNG preview: multiply by 2^exposure before tone mapping
};

struct Scene {
    std::string path;  // the file it was loaded from
    int width = 300, height = 450;
    CameraSpec camera;
    std::vector<MaterialSpec> materials;
    std::vector<Object> objects;
    std::vector<Sphere> spheres;
    std::vector<Quad> quads;          // includes the 6 faces of each box
    std::vector<Triangle> triangles;  // from meshes
    std::vector<AreaLight> area_lights;
    std::vector<PointLight> point_lights;
    PhotonSettings photons;
    SamplingSettings sampling;
    AdaptiveSettings adaptive;
    ProgressiveSettings progressive;
    GatherSettings final_gather;
    OutputSettings output;
    Mode mode = Mode::Adaptive;
    IndirectEstimator indirect = IndirectEstimator::Auto;
    uint32_t seed = 1;
    // Every effective setting after defaults and --set, as nested JSON with the file's
    // key names (goes into stats.json "settings" and `apm-engine info`).
    nlohmann::json settings;
    // The dotted keys set by --set overrides.
    std::set<std::string> overridden_keys;
};

struct Override {  // one --set key.path=value
    std::string path;
    std::string value;
};

// Parses and validates a scene file with the overrides applied on top of it.
// Throws SceneError (never anything else for bad input). Reads mesh files relative
// to the scene file's folder.
Scene load_scene(const std::string& path, const std::vector<Override>& overrides = {});

// Same, from YAML text (`origin` names it in error messages; meshes relative to cwd).
Scene load_scene_from_string(const std::string& yaml, const std::string& origin,
                             const std::vector<Override>& overrides = {});

// Scene::settings of a file that sets nothing: every setting at its default (the
// member initialisers above).
const nlohmann::json& default_settings();

// Parses "key.path=value" (throws SceneError on a malformed one).
Override parse_override(const std::string& text);

const char* to_string(Mode m);
const char* to_string(IndirectEstimator e);
const char* to_string(PhotonFilter f);
const char* to_string(PassDecisions d);
const char* to_string(MaterialType t);

}  // namespace apm
