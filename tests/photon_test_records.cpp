// Precomputed irradiance records (Christensen 1999): a record holds the global map's
// k-nearest estimate at its photon, and a lookup takes the nearest record whose normal
// agrees, so a record on a perpendicular face next to the query is passed over.
#include <gtest/gtest.h>

#include <limits>
#include <vector>

#include "engine/photon/irradiance_records.h"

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
    for (size_t i = 0; i < records.size(); ++i) {
        const abi::Photon& r = records.records()[i];
        const abi::Photon& p = map.photons()[3 * i];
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

}  // namespace
}  // namespace apm
