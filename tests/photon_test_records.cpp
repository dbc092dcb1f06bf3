// Precomputed irradiance records (Christensen 1999): a record holds the global map's
// k-nearest estimate at its photon, and a lookup takes the nearest record whose normal
// agrees, so a record on a perpendicular face next to the query is passed over.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

#include "engine/photon/irradiance_records.h"
#include "engine/photon/radius_grid.h"

namespace apm {
namespace {

abi::Photon make_photon(Vec3 p, Vec3 n, Vec3 power) {
    abi::Photon ph{};
    ph.position = {p.x, p.y, p.z};
    ph.normal_oct = encode_oct(n);
    ph.power = {power.x, power.y, power.z};
    return ph;
}

// A floor (y = 0, normal +y, photons of power 1) meeting a wall (x = 0, normal +x,
// power 3, from y = 0.1 up) along the z axis, both on a 0.05 grid, interleaved (every 3rd
// photon is on either face): the two faces' irradiances differ 3x.
std::vector<abi::Photon> corner_layout() {
    std::vector<abi::Photon> ph;
    for (int i = 0; i < 40; ++i)
        for (int j = 0; j < 40; ++j) {
            const float a = 0.025f + 0.05f * i, b = 0.025f + 0.05f * j;
            ph.push_back(make_photon(Vec3(a, 0, b), Vec3(0, 1, 0), Vec3(1.0f)));
            ph.push_back(make_photon(Vec3(0, a + 0.075f, b), Vec3(1, 0, 0), Vec3(3.0f)));
        }
    return ph;
}

const auto serial = [](int n, auto f) { f(0, n); };

TEST(IrradianceRecords, RecordHoldsTheKNearestEstimateAtItsPhoton) {
    const EstimateSettings s{20, 0.3f, PhotonFilter::Cone, 1.1f};
    PhotonMap map(corner_layout());
    IrradianceRecords records(map, 3, s, serial);
    ASSERT_EQ(records.size(), (map.size() + 2) / 3);  // photons 0, 3, 6, ...
    const std::vector<abi::Photon> recs = records.records(), every3 = map.every(3);
    for (size_t i = 0; i < records.size(); ++i) {
        const abi::Photon& r = recs[i];
        const abi::Photon& p = every3[i];
        ASSERT_EQ(r.normal_oct, p.normal_oct);
        Vec3 x(p.position.x, p.position.y, p.position.z);
        Vec3 e = map.irradiance(x, decode_oct(p.normal_oct), s);
        ASSERT_GT(e.x, 0.0f);
        EXPECT_EQ(r.position.x, p.position.x);
        EXPECT_EQ(r.power.x, e.x);
        EXPECT_EQ(r.power.z, e.z);
    }
}

// The nearest record with an agreeing normal, by brute force.
float nearest_agreeing(const IrradianceRecords& records, Vec3 x, Vec3 n) {
    float best = std::numeric_limits<float>::max(), value = -1;
    for (const abi::Photon& r : records.records()) {
        Vec3 d = Vec3(r.position.x, r.position.y, r.position.z) - x;
        if (dot(decode_oct(r.normal_oct), n) > IrradianceRecords::kNormalAgree &&
            dot(d, d) < best) {
            best = dot(d, d);
            value = r.power.x;
        }
    }
    return value;
}

TEST(IrradianceRecords, NormalTestRejectsTheRecordOnAPerpendicularFace) {
    const EstimateSettings s{20, 0.3f, PhotonFilter::Cone, 1.1f};
    PhotonMap map(corner_layout());
    IrradianceRecords records(map, 3, s, serial);
    // On the wall just above the floor: floor records lie closer than any wall record.
    const Vec3 x(0.0f, 0.004f, 0.975f), wall(1, 0, 0), floor(0, 1, 0);
    float closest = std::numeric_limits<float>::max();
    Vec3 closest_n;
    for (const abi::Photon& r : records.records()) {
        Vec3 d = Vec3(r.position.x, r.position.y, r.position.z) - x;
        if (dot(d, d) < closest)
            closest = dot(d, d), closest_n = decode_oct(r.normal_oct);
    }
    ASSERT_GT(dot(closest_n, floor), 0.99f);  // the trap: the nearest is on the floor

    Vec3 e;
    ASSERT_TRUE(records.lookup(x, wall, e));
    EXPECT_EQ(e.x, nearest_agreeing(records, x, wall));
    EXPECT_GT(e.x, 2.0f * nearest_agreeing(records, x, floor));  // the wall's, 3x

    ASSERT_TRUE(records.lookup(Vec3(0.004f, 0.0f, 1.0f), floor, e));
    EXPECT_EQ(e.x, nearest_agreeing(records, Vec3(0.004f, 0.0f, 1.0f), floor));
    // A normal halfway between the faces agrees with neither.
    EXPECT_FALSE(records.lookup(x, normalize(Vec3(1, 1, 0)), e));
}

// The squared distance as nanoflann's L2 metric sums it (x, then y, then z).
float l2(Vec3 x, const abi::Photon& p) {
    float d2 = 0, t = x.x - p.position.x;
    d2 += t * t;
    t = x.y - p.position.y;
    d2 += t * t;
    t = x.z - p.position.z;
    d2 += t * t;
    return d2;
}

TEST(RadiusGrid, QueryFindsExactlyThePointsWithinTheRadius) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(-1.0f, 1.0f);
    std::vector<abi::Photon> pts;
    for (int i = 0; i < 4000; ++i)  // a cloud, a dense cluster and a plane
        pts.push_back(make_photon(Vec3(u(rng), u(rng), u(rng)), Vec3(0, 1, 0), Vec3(1)));
    for (int i = 0; i < 2000; ++i)
        pts.push_back(
            make_photon(Vec3(0.3f, 0.3f, 0.3f) + Vec3(u(rng), u(rng), u(rng)) * 0.05f,
                        Vec3(0, 1, 0), Vec3(1)));
    for (int i = 0; i < 2000; ++i)
        pts.push_back(make_photon(Vec3(u(rng), -1.0f, u(rng)), Vec3(0, 1, 0), Vec3(1)));
    const float r = 0.07f;
    const RadiusGrid grid(pts, r);
    ASSERT_FALSE(grid.empty());
    for (int q = 0; q < 400; ++q) {
        Vec3 x(u(rng), u(rng), u(rng));
        if (q % 4 == 1) x = Vec3(0.3f, 0.3f, 0.3f) + x * 0.06f;
        if (q % 4 == 2) x.y = -1.0f + 0.05f * x.y;  // on and beside the plane
        if (q % 4 == 3) x = x * 1.05f;  // balls that reach past the grid's bounds
        std::set<uint32_t> expected, found;
        for (uint32_t i = 0; i < pts.size(); ++i)
            if (l2(x, pts[i]) < r * r) expected.insert(i);
        grid.query(x, [&](uint32_t i, float d2) {
            EXPECT_TRUE(found.insert(i).second) << "point " << i << " returned twice";
            EXPECT_EQ(d2, l2(x, pts[i]));  // bit for bit, as the kd-tree computes it
        });
        EXPECT_EQ(found, expected) << "query " << q;
    }
    // A query at an undefined point finds nothing (and reads no cell).
    grid.query(Vec3(std::nanf(""), 0.0f, 0.0f),
               [](uint32_t i, float) { ADD_FAILURE() << "NaN query found " << i; });
    // A radius far below the points' extent would need too many cells: no grid.
    pts.push_back(make_photon(Vec3(1e6f, 0, 0), Vec3(0, 1, 0), Vec3(1)));
    EXPECT_TRUE(RadiusGrid(pts, 1e-3f).empty());
    EXPECT_TRUE(RadiusGrid(pts, 0.0f).empty());
}

// The smooth field, by brute force: the k nearest records within h whose normal passes
// the map's agreement test, then those within kNormalAgree, weighted (1 - d^2/h^2)^2.
Vec3 smooth_brute_force(const std::vector<abi::Photon>& records,
                        const EstimateSettings& s, Vec3 x, Vec3 n) {
    std::vector<std::pair<float, const abi::Photon*>> near;
    for (const abi::Photon& r : records)
        if (l2(x, r) < s.max_radius * s.max_radius &&
            photon_normal_agrees(r.normal_oct, n))
            near.push_back({l2(x, r), &r});
    std::sort(near.begin(), near.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    if (near.size() > size_t(IrradianceRecords::kSmoothCandidates))
        near.resize(IrradianceRecords::kSmoothCandidates);
    double w = 0, e = 0;
    for (const auto& [d2, r] : near) {
        if (!(dot(decode_oct(r->normal_oct), n) > IrradianceRecords::kNormalAgree))
            continue;
        const double t = 1.0 - double(d2) / (double(s.max_radius) * s.max_radius);
        w += t * t;
        e += t * t * r->power.x;
    }
    return Vec3(float(e / w));
}

// lookup(), by brute force: of the kCandidates nearest records within 2 h whose normal
// passes the map's test, the nearest within kNormalAgree.
float lookup_brute_force(const std::vector<abi::Photon>& records,
                         const EstimateSettings& s, Vec3 x, Vec3 n) {
    std::vector<std::pair<float, const abi::Photon*>> near;
    const float r = 2.0f * s.max_radius;
    for (const abi::Photon& rec : records)
        if (l2(x, rec) < r * r && photon_normal_agrees(rec.normal_oct, n))
            near.push_back({l2(x, rec), &rec});
    std::sort(near.begin(), near.end(),
              [](const auto& a, const auto& b) { return a.first < b.first; });
    if (near.size() > size_t(IrradianceRecords::kCandidates))
        near.resize(IrradianceRecords::kCandidates);
    for (const auto& [d2, rec] : near)
        if (dot(decode_oct(rec->normal_oct), n) > IrradianceRecords::kNormalAgree)
            return rec->power.x;
    return -1;
}

TEST(IrradianceRecords, SmoothFieldAndLookupTakeTheNearestAgreeingRecords) {
    // Photons of varying power on the corner's floor and wall, dense enough that more
    // than kSmoothCandidates records lie within h (the cap is exercised).
    std::mt19937 rng(11);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<abi::Photon> ph;
    for (int i = 0; i < 60000; ++i) {
        const float a = u(rng), b = u(rng), p = 1.0f + a + 2.0f * b;
        ph.push_back(u(rng) < 0.5f
                         ? make_photon(Vec3(a, 0, b), Vec3(0, 1, 0), Vec3(p * 1e-4f))
                         : make_photon(Vec3(0, a, b), Vec3(1, 0, 0), Vec3(p * 3e-4f)));
    }
    // And three times as many on the floor with a normal 40 degrees off: they pass the
    // map's test (dot > 0.5) but not kNormalAgree, so that a lookup's nearest agreeing
    // record often lies beyond the kCandidates nearest, or is not among them at all.
    const Vec3 tilted(std::sin(0.698f), std::cos(0.698f), 0.0f);
    for (int i = 0; i < 90000; ++i) {
        const float a = u(rng), b = u(rng);
        ph.push_back(make_photon(Vec3(a, 0, b), tilted, Vec3((2.0f + a) * 1e-4f)));
    }
    const EstimateSettings s{40, 0.08f, PhotonFilter::Cone, 1.1f};
    PhotonMap map(std::move(ph));
    IrradianceRecords records(map, 4, s, serial);
    const std::vector<abi::Photon> recs = records.records();
    int capped = 0, few_within_h = 0, misses = 0;
    for (int q = 0; q < 200; ++q) {
        const bool on_floor = q % 2;
        const float a = u(rng), b = u(rng);
        const Vec3 x = on_floor ? Vec3(a, 0, b) : Vec3(0, a, b);
        const Vec3 n = on_floor ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
        int within = 0;
        for (const abi::Photon& r : recs)
            within += l2(x, r) < s.max_radius * s.max_radius &&
                      photon_normal_agrees(r.normal_oct, n);
        capped += within > IrradianceRecords::kSmoothCandidates;
        Vec3 e, grad[3];
        ASSERT_TRUE(records.smooth(x, n, e, grad)) << q;
        EXPECT_NEAR(e.x, smooth_brute_force(recs, s, x, n).x, 2e-6f * e.x) << q;
        // The lookup at the same point, and off the surface (a gather hit's position is
        // not on the record's plane either): at 0.98 h fewer than kCandidates records
        // lie within h, at 1.2 h none.
        for (const Vec3 at :
             {x, x + n * (0.5f * s.max_radius), x + n * (0.98f * s.max_radius),
              x + n * (1.2f * s.max_radius)}) {
            const bool hit = records.lookup(at, n, e);
            EXPECT_EQ(hit ? e.x : -1.0f, lookup_brute_force(recs, s, at, n)) << q;
            misses += !hit;
            int near = 0;
            for (const abi::Photon& r : recs)
                near += l2(at, r) < s.max_radius * s.max_radius &&
                        photon_normal_agrees(r.normal_oct, n);
            few_within_h += near > 0 && near < IrradianceRecords::kCandidates;
        }
    }
    EXPECT_GT(capped, 100);       // most queries had more records within h than the cap
    EXPECT_GT(few_within_h, 50);  // and lookups with fewer than kCandidates within h
    EXPECT_GT(misses, 10);        // and none within kNormalAgree among the nearest
}

}  // namespace
}  // namespace apm
