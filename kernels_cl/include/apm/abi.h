// Structs and constants shared by the host (C++) and the kernels (OpenCL C).
// This is the only definition of each; the host includes it inside namespace apm::abi
// and a test compares its layout and constants with what the device compiler makes of
// them: a probe among the test kernels (tests/kernels_cl/), checked by
// tests/render_test_abi.cpp and python/tests/test_abi.py. python/apm/abi.py reads
// this file for the NumPy dtypes and constants of the pyopencl tests.
//
// Layout rules: no 3-vectors (OpenCL pads float3 to 16 bytes), only 4-byte scalars,
// every struct a multiple of 16 bytes, integers never hidden in float lanes
// (docs/PERFORMANCE.md, "PoCL pitfalls", 1).
#ifndef APM_ABI_H
#define APM_ABI_H

#include "apm/device.h"

#if !APM_DEVICE_CODE
namespace apm::abi {
#endif

typedef struct Float3 {
    float x, y, z;
} Float3;

// ---- Materials ----
#define APM_MAT_DIFFUSE 0
#define APM_MAT_MIRROR 1
#define APM_MAT_DIELECTRIC 2
#define APM_MAT_PHONG 3
#define APM_MAT_EMITTER 4

typedef struct Material {
    Float3 color0;   // diffuse albedo | mirror reflectance | dielectric tint | phong kd |
                     // emitter radiance
    int type;        // APM_MAT_*
    Float3 color1;   // phong ks (unused otherwise)
    float ior;       // dielectric index of refraction
    float exponent;  // phong exponent
    int light;       // emitter: index into the light array, else -1
    int pad0, pad1;
} Material;

// ---- Primitives ----
#define APM_PRIM_SPHERE 0
#define APM_PRIM_TRIANGLE 1
#define APM_PRIM_QUAD 2  // parallelogram p0 + u*e1 + v*e2, u,v in [0,1]

typedef struct Prim {
    Float3 p0;  // sphere centre | triangle v0 | quad corner
    int type;   // APM_PRIM_*
    Float3 e1;  // sphere: (radius, radius^2, 0) | triangle/quad edge 1
    int material;
    Float3 e2;   // triangle/quad edge 2
    int object;  // scene object (shape entry) this primitive belongs to
    Float3 n;    // triangle/quad unit geometric normal, cross(e1, e2) direction
    int pad;
} Prim;

// ---- BVH (flattened depth-first; left child of an inner node is the next node) ----
typedef struct BvhNode {
    float bmin[3];
    int offset;  // leaf: first index into the primitive index array; inner: right child
    float bmax[3];
    int count;  // leaf: number of primitives (> 0); inner: -(split axis + 1)
} BvhNode;

// ---- Lights ----
#define APM_LIGHT_AREA 0
#define APM_LIGHT_POINT 1

typedef struct Light {
    Float3 p0;        // area: corner | point: position
    int type;         // APM_LIGHT_*
    Float3 e1;        // area: edge 1
    int prim;         // area: index of its emitter primitive, else -1
    Float3 e2;        // area: edge 2
    float area;       // area: |e1 x e2|
    Float3 n;         // area: unit normal; it emits on this side only
    float power_lum;  // total emitted power (luminance-weighted), for budget splits
    Float3 radiance;  // area: emitted radiance | point: radiant intensity
    int pad;
} Light;

// ---- Camera (pinhole) ----
typedef struct Camera {
    Float3 origin;
    int width;
    Float3 forward;  // unit view direction
    int height;
    Float3 right;  // scaled by tan(fov/2) * aspect
    int pad0;
    Float3 up;  // scaled by tan(fov/2)
    int pad1;
} Camera;

// ---- Photon tracing ----
#define APM_MAP_GLOBAL 0
#define APM_MAP_CAUSTIC 1

// Photon.info bit layout.
#define APM_PHOTON_BOUNCE_MASK 0xffu       // diffuse-or-specular bounces before this hit
#define APM_PHOTON_DIFFUSE_BEFORE 0x100u   // >= 1 diffuse bounce before: indirect light
#define APM_PHOTON_SPECULAR_BEFORE 0x200u  // >= 1 specular bounce before
#define APM_PHOTON_DEPTH_SHIFT 16u         // adaptive refinement depth (bits 16..23)

typedef struct Photon {
    Float3 position;
    uint normal_oct;  // surface normal, octahedral 2x16-bit encoding
    Float3 power;     // watts (RGB)
    uint info;        // APM_PHOTON_* bits
} Photon;

#define APM_PHOTON_EDGE 0x400u  // its emission cell straddled an edge

// One emission batch: the photons of one map from one light (towards one caustic
// target for the caustic map), as a list of cells of the light's direction domain
// [0,1)^2 (a coarse grid_x * grid_y stratification, refined where predictions
// disagree). Each cell is one photon path.
typedef struct EmitBatch {
    int light;
    int map;           // APM_MAP_*
    int target;        // caustic: index into the caustic target array; global: -1
    int num_cells;     // cells in this launch
    int coarse_cells;  // cells of the coarse grid (the caustic balance weight)
    int refine;        // 1: predict at the cell's corners, queue disagreeing cells
    uint seed;
    int max_bounces;
    int num_targets;     // caustic targets (for the balance weight)
    int capacity;        // photon buffer capacity
    float power_scale;   // global: pi A (area) or 4 pi (point), times the cell's measure
    int queue_capacity;  // refinement queue capacity
    int max_depth;       // cells at this depth are never refined
    // Caustic map: a cell is refined too when its neighbouring photons are predicted to
    // land further apart than this on the receiving surface (scene units; 0: off).
    float spread_limit;
    int pad0, pad1;
} EmitBatch;

// One emission cell: a rectangle of the direction domain and the point on the light
// it emits from (children of a refined cell keep their parent's point, as the
// paper's neighbouring photons do: they vary PN = PL + VD at a fixed PL).
typedef struct PhotonCell {
    float u0, v0;        // corner of the direction rectangle in [0,1)^2
    float du, dv;        // its size
    float pos_u, pos_v;  // emission point on the light in [0,1)^2; < 0: draw one
    uint path;           // unique id: random stream and deterministic order
    int depth;           // subdivision level (0: coarse)
    uint flags;          // APM_CELL_*
    int pad0, pad1, pad2;
} PhotonCell;

#define APM_CELL_EDGE 1u    // this cell or an ancestor straddled an edge
#define APM_CELL_SPREAD 2u  // on a queued cell: refined for its photons' spread only
// On a queued cell: how many of its 4 corners' predicted classifications differ from
// the centre's (a fold or a spread counts 2), bits 8-10; the host ranks cells by it.
#define APM_CELL_CORNERS_SHIFT 8
#define APM_CELL_CORNERS_MASK 0x700u

// A caustic target: a bounding sphere of one specular object.
typedef struct CausticTarget {
    Float3 center;
    float radius;
    int cells;  // photons aimed at this target from each light (balance weight)
    int pad0, pad1, pad2;
} CausticTarget;

// ---- Eye pass ----
// Eye_Trace's per-sub-sample word: sub-sample index | (side << shift), where a
// supersampled pixel has side = n (n x n sub-samples) and one that is not has side = 1.
#define APM_SUBSAMPLE_SIDE_SHIFT 16
#define APM_SUBSAMPLE_INDEX_MASK 0xffff
#define APM_SUBSAMPLE_PACK(index, side) ((index) | ((side) << APM_SUBSAMPLE_SIDE_SHIFT))

// ---- Predictions ----
// Neighbour offsets per prediction (the lanes of a float8).
#define APM_MAX_OFFSETS 8
// Hops of a predicted specular chain, the first one included.
#define APM_PATH_MAX 8
// Adaptive AA checks every reflect/refract pattern of the first this-many dielectric
// hits of a pixel's path (deeper ones refract).
#define APM_AA_BRANCH_DEPTH 3
// The 4 corners, then the 4 edge midpoints, of the unit square centred on 0: k = 0..3:
// (-,-), (+,-), (+,+), (-,+) half a side; k = 4..7: (0,-), (+,0), (0,+), (-,0). The
// pixel's neighbour points (in pixels) and the area light's points (in edge lengths).
// Lists for an initialiser: (float8)(APM_SQUARE_POINTS_X) or {APM_SQUARE_POINTS_X}.
#define APM_SQUARE_POINTS_X -0.5f, 0.5f, 0.5f, -0.5f, 0.0f, 0.5f, 0.0f, -0.5f
#define APM_SQUARE_POINTS_Y -0.5f, -0.5f, 0.5f, 0.5f, -0.5f, 0.0f, 0.5f, 0.0f
// Points used by the pixel prediction: the corners, with the midpoints (aa_midpoints).
#define APM_PIXEL_POINTS_CORNERS 4
#define APM_PIXEL_POINTS_MIDPOINTS 8

typedef struct EyeParams {
    int first_pixel;  // tile start (row-major pixel index)
    int num_pixels;   // pixels in this tile
    int aa_n;         // n: n x n stratified sub-samples for a supersampled pixel
    int max_hits;     // hit-record slots per sub-sample
    int max_specular_depth;
    float min_throughput;  // specular branches below this weight: Russian roulette
    uint seed;
    int num_lights;
    int light_samples_x;  // m = light_samples_x * light_samples_y stratified samples
    int light_samples_y;
    int num_samples;     // sub-samples in this tile (sum over its pixels)
    int adaptive_light;  // 1: m samples only where a light test's prediction disagrees
    int aa_midpoints;    // 1: AA predicts at the pixel's edge midpoints too
    float highlight_threshold;  // Phong lobe value, relative to its peak
    // 1: a pixel with one sub-sample draws it anywhere in the pixel, not at its centre
    // (progressive passes: their mean then integrates the pixel, as the reference does).
    int jitter_single;
    int pad1;
} EyeParams;

// Eye_Inspect's report on one pixel, for the viewer's inspector: its centre path's
// classification per hop, the object predicted at each neighbour point and the object
// a ray traced through that point really hits (-1: a miss, -2: no such hop).
typedef struct PixelInspect {
    int points;         // neighbour points used: APM_PIXEL_POINTS_*
    int hops;           // hops of the centre's path
    uint disagree;      // bit k: point k predicted to differ (Eye_Classify's decision)
    uint refract_bits;  // the branch pattern reported (bit k: refract at dielectric k)
    float dx[APM_MAX_OFFSETS], dy[APM_MAX_OFFSETS];  // the points, pixels from the centre
    int centre[APM_PATH_MAX];
    int predicted[APM_PATH_MAX][APM_MAX_OFFSETS];
    int actual[APM_PATH_MAX][APM_MAX_OFFSETS];
} PixelInspect;

// Shade_Direct's decision per shading point (bits of an int per hit-record slot).
#define APM_DECIDE_SHADE 1        // the shade (attached shadow) prediction disagreed
#define APM_DECIDE_SHADOW 2       // the cast-shadow prediction disagreed
#define APM_DECIDE_HIGHLIGHT 4    // the highlight prediction disagreed
#define APM_DECIDE_OVERSAMPLED 8  // an area light was sampled m > 1 times

// A diffuse or glossy shading point reached by an eye path.
typedef struct HitRecord {
    Float3 position;
    int material;
    Float3 normal;  // shading normal, facing the incoming ray
    int pixel;      // row-major pixel index
    Float3 weight;  // path throughput times the sub-sample weight (1/n^2 or 1)
    uint sample;    // sub-sample index within the pixel (for the light-sampling seed)
    Float3 wo;      // unit direction back along the incoming ray
    int pad;
} HitRecord;

// ---- Final gathering (indirect: final_gather; kernels_cl/final_gather.cl) ----
typedef struct GatherParams {
    int num_points;  // shading points in this launch
    int rays_x;      // rays_x * rays_y stratified cosine rays per point
    int rays_y;
    int max_specular_depth;  // specular bounces a gather ray follows at most
    uint seed;
    int pad0, pad1, pad2;
} GatherParams;

// Where one gather ray ends: the diffuse or glossy point it reaches through any mirrors
// and glass, with the throughput of those bounces. weight = 0: it adds nothing (a miss,
// an emitter, or more than max_specular_depth bounces).
typedef struct GatherHit {
    Float3 position;
    int material;
    Float3 normal;  // facing the gather ray
    int pad0;
    Float3 weight;
    int pad1;
} GatherHit;

// A cache record's gather ray (Gather_Records): a GatherHit's fields, with the
// derivatives of the gather hit point with respect to the record's image-plane position.
typedef struct GatherDualHit {
    Float3 position;
    int material;
    Float3 normal;
    int pad0;
    Float3 weight;
    int pad1;
    Float3 dx_dpx;  // d position / d (image x), pixels
    int pad2;
    Float3 dx_dpy;  // d position / d (image y)
    int pad3;
} GatherDualHit;

// A cache record's camera hit, traced once for all its gather rays (Gather_RecordFrames
// writes it, Gather_Records reads it): the hit point and its facing normal with their
// first derivatives with respect to the image-plane position, and the surface point the
// gather rays leave from with its rounding error (ray_offset.h). prim -1: no record.
typedef struct GatherFrame {
    Float3 x;  // the hit point (the dual hit's value)
    int prim;
    Float3 x_dpx;  // d x / d (image x), pixels
    int pad0;
    Float3 x_dpy;
    int pad1;
    Float3 n;  // the facing normal
    int pad2;
    Float3 n_dpx;
    int pad3;
    Float3 n_dpy;
    int pad4;
    Float3 surface;  // the hit recomputed from the primitive (Prim_HitPoint)
    int pad5;
    Float3 error;  // its rounding error bound
    int pad6;
} GatherFrame;

#if !APM_DEVICE_CODE
}  // namespace apm::abi
#endif

// ---- The host's check of the layout above, field by field ----
// APM_ABI_LAYOUT(T, size, field, offset, ...) asserts sizeof(T) (a multiple of 16 bytes)
// and the offsetof of each field. Changing a number here changes the ABI; the probe
// kernel's tests compare the device compiler's view with the host's
// (tests/render_test_abi.cpp, python/tests/test_abi.py, which also checks that this
// list names every field of every struct).
#if !APM_DEVICE_CODE
#include <cstddef>

namespace apm::abi {

// One static_assert per (field, offset) pair, by the __VA_OPT__ recursion idiom: each
// rescan unrolls one more pair, and APM_ABI_EXPAND rescans enough for 40 fields.
#define APM_ABI_EXPAND(...) APM_ABI_EXPAND3(APM_ABI_EXPAND3(APM_ABI_EXPAND3(__VA_ARGS__)))
#define APM_ABI_EXPAND3(...) \
    APM_ABI_EXPAND1(APM_ABI_EXPAND1(APM_ABI_EXPAND1(__VA_ARGS__)))
#define APM_ABI_EXPAND1(...) APM_ABI_RESCAN(APM_ABI_RESCAN(APM_ABI_RESCAN(__VA_ARGS__)))
#define APM_ABI_RESCAN(...) __VA_ARGS__
#define APM_ABI_AT(T, field, offset, ...)                                            \
    static_assert(offsetof(T, field) == (offset), #T "." #field ": offset changed"); \
    __VA_OPT__(APM_ABI_AT_AGAIN APM_ABI_PARENS(T, __VA_ARGS__))
#define APM_ABI_PARENS ()
#define APM_ABI_AT_AGAIN() APM_ABI_AT
#define APM_ABI_OFFSETS(T, ...) APM_ABI_EXPAND(APM_ABI_AT(T, __VA_ARGS__))
#define APM_ABI_LAYOUT(T, size, ...)                                             \
    static_assert(sizeof(T) == (size) && (size) % 16 == 0, #T ": size changed"); \
    APM_ABI_OFFSETS(T, __VA_ARGS__)

static_assert(sizeof(Float3) == 12, "Float3: three floats, no padding");
APM_ABI_OFFSETS(Float3, x, 0, y, 4, z, 8);
APM_ABI_LAYOUT(Material, 48, color0, 0, type, 12, color1, 16, ior, 28, exponent, 32,
               light, 36, pad0, 40, pad1, 44);
APM_ABI_LAYOUT(Prim, 64, p0, 0, type, 12, e1, 16, material, 28, e2, 32, object, 44, n, 48,
               pad, 60);
APM_ABI_LAYOUT(BvhNode, 32, bmin, 0, offset, 12, bmax, 16, count, 28);
APM_ABI_LAYOUT(Light, 80, p0, 0, type, 12, e1, 16, prim, 28, e2, 32, area, 44, n, 48,
               power_lum, 60, radiance, 64, pad, 76);
APM_ABI_LAYOUT(Camera, 64, origin, 0, width, 12, forward, 16, height, 28, right, 32, pad0,
               44, up, 48, pad1, 60);
APM_ABI_LAYOUT(Photon, 32, position, 0, normal_oct, 12, power, 16, info, 28);
APM_ABI_LAYOUT(EmitBatch, 64, light, 0, map, 4, target, 8, num_cells, 12, coarse_cells,
               16, refine, 20, seed, 24, max_bounces, 28, num_targets, 32, capacity, 36,
               power_scale, 40, queue_capacity, 44, max_depth, 48, spread_limit, 52, pad0,
               56, pad1, 60);
APM_ABI_LAYOUT(PhotonCell, 48, u0, 0, v0, 4, du, 8, dv, 12, pos_u, 16, pos_v, 20, path,
               24, depth, 28, flags, 32, pad0, 36, pad1, 40, pad2, 44);
APM_ABI_LAYOUT(CausticTarget, 32, center, 0, radius, 12, cells, 16, pad0, 20, pad1, 24,
               pad2, 28);
APM_ABI_LAYOUT(EyeParams, 64, first_pixel, 0, num_pixels, 4, aa_n, 8, max_hits, 12,
               max_specular_depth, 16, min_throughput, 20, seed, 24, num_lights, 28,
               light_samples_x, 32, light_samples_y, 36, num_samples, 40, adaptive_light,
               44, aa_midpoints, 48, highlight_threshold, 52, jitter_single, 56, pad1,
               60);
APM_ABI_LAYOUT(HitRecord, 64, position, 0, material, 12, normal, 16, pixel, 28, weight,
               32, sample, 44, wo, 48, pad, 60);
APM_ABI_LAYOUT(GatherParams, 32, num_points, 0, rays_x, 4, rays_y, 8, max_specular_depth,
               12, seed, 16, pad0, 20, pad1, 24, pad2, 28);
APM_ABI_LAYOUT(GatherHit, 48, position, 0, material, 12, normal, 16, pad0, 28, weight, 32,
               pad1, 44);
APM_ABI_LAYOUT(GatherDualHit, 80, position, 0, material, 12, normal, 16, pad0, 28, weight,
               32, pad1, 44, dx_dpx, 48, pad2, 60, dx_dpy, 64, pad3, 76);
APM_ABI_LAYOUT(GatherFrame, 128, x, 0, prim, 12, x_dpx, 16, pad0, 28, x_dpy, 32, pad1, 44,
               n, 48, pad2, 60, n_dpx, 64, pad3, 76, n_dpy, 80, pad4, 92, surface, 96,
               pad5, 108, error, 112, pad6, 124);
APM_ABI_LAYOUT(PixelInspect, 624, points, 0, hops, 4, disagree, 8, refract_bits, 12, dx,
               16, dy, 48, centre, 80, predicted, 112, actual, 368);

}  // namespace apm::abi
#endif

#endif  // APM_ABI_H
