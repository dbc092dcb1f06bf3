// Photon map: k-NN selection against brute force, irradiance on analytic layouts,
// the normal check, the radius cap, the cone filter and the octahedral normal code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <set>
#include <thread>
#include <vector>

#include "engine/photon/photon_map.h"

namespace apm {
namespace {

constexpr double kPi = 3.14159265358979323846;

abi::Photon make_photon(Vec3 p, Vec3 n, Vec3 power) {
    abi::Photon ph{};
    ph.position = {p.x, p.y, p.z};
    ph.normal_oct = encode_oct(n);
    ph.power = {power.x, power.y, power.z};
    ph.info = 0;
    return ph;
}

Vec3 random_unit(std::mt19937& rng) {
    std::normal_distribution<float> g(0.0f, 1.0f);
    for (;;) {
        Vec3 v(g(rng), g(rng), g(rng));
        float l = length(v);
        if (l > 1e-3f) return v / l;
    }
}

// nanoflann's L2_Simple metric, in the same float operations.
float dist2(Vec3 q, const abi::Photon& p) {
    float dx = q.x - p.position.x, dy = q.y - p.position.y, dz = q.z - p.position.z;
    return dx * dx + dy * dy + dz * dz;
}

// The reference selection: every photon within the cap whose decoded normal agrees,
// sorted by distance, the first k.
struct Ref {
    uint32_t index;
    float d2;
};
std::vector<Ref> brute_force(const std::vector<abi::Photon>& ph, Vec3 x, Vec3 n,
                             const EstimateSettings& s) {
    std::vector<Ref> all;
    const float radius2 = s.max_radius * s.max_radius;
    for (uint32_t i = 0; i < ph.size(); ++i) {
        float d2 = dist2(x, ph[i]);
        if (d2 < radius2 && dot(decode_oct(ph[i].normal_oct), n) > 0.5f)
            all.push_back({i, d2});
    }
    std::sort(all.begin(), all.end(),
              [](const Ref& a, const Ref& b) { return a.d2 < b.d2; });
    if (all.size() > static_cast<size_t>(s.k)) all.resize(s.k);
    return all;
}

// The estimate of photon_map.h's contract, in double, from a given selection.
Vec3 reference_irradiance(const std::vector<abi::Photon>& ph, const std::vector<Ref>& sel,
                          const EstimateSettings& s) {
    double r2 = sel.size() == static_cast<size_t>(s.k)
                    ? sel.back().d2
                    : double(s.max_radius) * s.max_radius;
    double r = std::sqrt(r2);
    double sum[3] = {0, 0, 0};
    for (const Ref& f : sel) {
        double w = s.filter == PhotonFilter::Cone
                       ? 1.0 - std::sqrt(double(f.d2)) / (s.cone_k * r)
                       : 1.0;
        sum[0] += w * ph[f.index].power.x;
        sum[1] += w * ph[f.index].power.y;
        sum[2] += w * ph[f.index].power.z;
    }
    double norm = s.filter == PhotonFilter::Cone ? (1.0 - 2.0 / (3.0 * s.cone_k)) : 1.0;
    double area = norm * kPi * r2;
    return {float(sum[0] / area), float(sum[1] / area), float(sum[2] / area)};
}

void expect_rel_near(Vec3 got, Vec3 want, double rel, const char* what) {
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(got[c], want[c], rel * std::fabs(want[c]) + 1e-30)
            << what << " channel " << c;
}

// Photons on a jittered grid over [0,1]^2 on z = 0, one per cell, normals +z, each
// carrying total_flux / N: a uniform irradiance total_flux / 1 m^2.
std::vector<abi::Photon> jittered_floor(int cells, Vec3 total_flux, uint32_t seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<abi::Photon> ph;
    ph.reserve(size_t(cells) * cells);
    const float h = 1.0f / cells;
    const Vec3 each = total_flux / float(cells * cells);
    for (int j = 0; j < cells; ++j)
        for (int i = 0; i < cells; ++i)
            ph.push_back(
                make_photon({(i + u(rng)) * h, (j + u(rng)) * h, 0.0f}, {0, 0, 1}, each));
    return ph;
}

// ---- k-NN selection ----

TEST(PhotonMap, KnnMatchesBruteForceOnRandomPhotons) {
    std::mt19937 rng(12345);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<abi::Photon> ph;
    for (int i = 0; i < 20000; ++i) {
        // Half the normals random (so the normal check rejects many), half +z.
        Vec3 n = i % 2 ? random_unit(rng) : Vec3(0, 0, 1);
        ph.push_back(make_photon({u(rng), u(rng), u(rng)}, n, {u(rng), u(rng), u(rng)}));
    }
    PhotonMap map(ph);
    ASSERT_EQ(map.size(), ph.size());

    int capped = 0, full = 0;
    for (int k : {1, 7, 50, 300}) {
        for (int q = 0; q < 60; ++q) {
            EstimateSettings s;
            s.k = k;
            s.max_radius = 0.12f;
            Vec3 x(u(rng), u(rng), u(rng));
            Vec3 n = q % 3 ? random_unit(rng) : Vec3(0, 0, 1);
            std::vector<Ref> want = brute_force(ph, x, n, s);
            std::vector<PhotonNeighbor> got = map.gather(x, n, s);
            ASSERT_EQ(got.size(), want.size()) << "k=" << k << " query " << q;
            (want.size() == size_t(k) ? full : capped)++;

            // Compare distances, not indices, so equal distances may pick either photon.
            std::vector<float> gd;
            std::set<uint32_t> seen;
            for (const PhotonNeighbor& g : got) {
                ASSERT_LT(g.index, ph.size());
                EXPECT_TRUE(seen.insert(g.index).second) << "photon returned twice";
                EXPECT_FLOAT_EQ(g.dist2, dist2(x, ph[g.index]));
                EXPECT_GT(dot(decode_oct(ph[g.index].normal_oct), n), 0.5f);
                gd.push_back(g.dist2);
            }
            std::sort(gd.begin(), gd.end());
            for (size_t i = 0; i < gd.size(); ++i) EXPECT_FLOAT_EQ(gd[i], want[i].d2);

            for (PhotonFilter f : {PhotonFilter::None, PhotonFilter::Cone}) {
                s.filter = f;
                expect_rel_near(map.irradiance(x, n, s),
                                reference_irradiance(ph, want, s), 1e-4,
                                "irradiance vs brute force");
            }
        }
    }
    // The queries exercised both regimes (k found, and fewer than k under the cap).
    EXPECT_GT(full, 20);
    EXPECT_GT(capped, 20);
}

TEST(PhotonMap, KnnTiesOnIntegerGrid) {
    // Squared distances from a grid point are small integers: many exact ties.
    std::vector<abi::Photon> ph;
    for (int j = 0; j <= 20; ++j)
        for (int i = 0; i <= 20; ++i)
            ph.push_back(make_photon({float(i), float(j), 0.0f}, {0, 0, 1}, {1, 1, 1}));
    PhotonMap map(ph);
    EstimateSettings s;
    s.max_radius = 10.0f;
    s.filter = PhotonFilter::None;
    const Vec3 x(10, 10, 0), n(0, 0, 1);
    // k = 7 ends inside the tie at d^2 = 2 (4 candidates, 2 taken); k = 13 after d^2 = 4.
    for (int k : {7, 13}) {
        s.k = k;
        std::vector<Ref> want = brute_force(ph, x, n, s);
        std::vector<PhotonNeighbor> got = map.gather(x, n, s);
        ASSERT_EQ(got.size(), size_t(k));
        std::vector<float> gd;
        for (const PhotonNeighbor& g : got) gd.push_back(g.dist2);
        std::sort(gd.begin(), gd.end());
        for (int i = 0; i < k; ++i)
            EXPECT_EQ(gd[i], want[i].d2) << "k=" << k << " i=" << i;
        double r2 = want.back().d2;
        EXPECT_NEAR(map.irradiance(x, n, s).x, k / (kPi * r2), 1e-5 * k / (kPi * r2));
    }
}

// ---- Analytic layouts ----

// Jittered grid with N photons per m^2: the count in a disc of radius r fluctuates
// only through the cells its rim crosses (~2 pi r sqrt(N) cells, variance <= 1/4
// each), so for k = 100 (r ~ 5.6 cells) one estimate has a relative standard deviation
// of about sqrt(2 pi 5.6 / 4) / 100 ~ 3 %, and the k-th photon lying on the rim biases
// k / (pi r^2) by about +0.5 / k = +0.5 %. Tolerances: 12 % (4 sigma) per query, 2 %
// on the mean of 225 queries (bias plus 4 sigma / 15); a wrong area, filter weight or
// normalisation is off by at least 30 %.
TEST(PhotonMap, UniformLayoutGivesFluxOverArea) {
    const Vec3 flux(3.0f, 2.0f, 1.0f);  // watts over 1 m^2
    PhotonMap map(jittered_floor(300, flux, 7));
    for (PhotonFilter f : {PhotonFilter::None, PhotonFilter::Cone}) {
        EstimateSettings s;
        s.k = 100;
        s.max_radius = 0.1f;  // r_100 ~ 0.019: the cap is not reached
        s.filter = f;
        double mean = 0, worst = 0;
        int count = 0;
        for (int j = 0; j < 15; ++j)
            for (int i = 0; i < 15; ++i) {
                // Away from the edges by more than the cap.
                Vec3 x(0.25f + 0.5f * i / 14, 0.25f + 0.5f * j / 14, 0.0f);
                Vec3 e = map.irradiance(x, {0, 0, 1}, s);
                // Colour ratios are exact: every photon carries the same spectrum.
                EXPECT_NEAR(e.y / e.x, 2.0 / 3.0, 1e-5);
                EXPECT_NEAR(e.z / e.x, 1.0 / 3.0, 1e-5);
                double rel = e.x / flux.x - 1.0;
                EXPECT_LT(std::fabs(rel), 0.12) << "query " << i << "," << j;
                mean += rel;
                worst = std::max(worst, std::fabs(rel));
                ++count;
            }
        mean /= count;
        std::printf("filter %s: mean relative error %+.4f, worst %.4f\n",
                    f == PhotonFilter::Cone ? "cone" : "none", mean, worst);
        EXPECT_LT(std::fabs(mean), 0.02);
    }
}

TEST(PhotonMap, ConeFilterNormalisationOnUniformLayout) {
    // The cone weights sum to (1 - 2 / (3 k)) pi r^2 rho on a uniform density, so the
    // normalised cone estimate matches the unfiltered one for every cone constant
    // (unnormalised it would be low by 1/3 ... 2/3).
    PhotonMap map(jittered_floor(300, Vec3(1.0f), 11));
    for (float ck : {1.0f, 1.1f, 2.0f}) {
        double ratio = 0;
        int count = 0;
        for (int j = 0; j < 10; ++j)
            for (int i = 0; i < 10; ++i) {
                Vec3 x(0.3f + 0.4f * i / 9, 0.3f + 0.4f * j / 9, 0.0f);
                EstimateSettings s;
                s.k = 100;
                s.cone_k = ck;
                s.filter = PhotonFilter::Cone;
                double cone = map.irradiance(x, {0, 0, 1}, s).x;
                s.filter = PhotonFilter::None;
                double none = map.irradiance(x, {0, 0, 1}, s).x;
                ratio += cone / none;
                ++count;
            }
        ratio /= count;
        // Same photons, so the rim fluctuation largely cancels: 2 % is generous.
        EXPECT_NEAR(ratio, 1.0, 0.02) << "cone_k " << ck;
    }
}

TEST(PhotonMap, ConeFilterWeightsExactOnKnownDistances) {
    // Four photons at known distances in the query plane, k = 4: r is the farthest.
    const float d[4] = {0.01f, 0.02f, 0.03f, 0.04f};
    const float power[4] = {1.0f, 2.0f, 3.0f, 4.0f};
    std::vector<abi::Photon> ph;
    for (int i = 0; i < 4; ++i) {
        float a = 1.3f * i;
        ph.push_back(
            make_photon({0.5f + d[i] * std::cos(a), 0.5f + d[i] * std::sin(a), 0.0f},
                        {0, 0, 1}, Vec3(power[i])));
    }
    PhotonMap map(ph);
    for (float ck : {1.0f, 1.1f, 3.0f}) {
        EstimateSettings s;
        s.k = 4;
        s.max_radius = 0.1f;
        s.filter = PhotonFilter::Cone;
        s.cone_k = ck;
        const double r = 0.04;
        double sum = 0;
        for (int i = 0; i < 4; ++i) sum += (1.0 - d[i] / (ck * r)) * power[i];
        double want = sum / ((1.0 - 2.0 / (3.0 * ck)) * kPi * r * r);
        EXPECT_NEAR(map.irradiance({0.5f, 0.5f, 0.0f}, {0, 0, 1}, s).x, want, 1e-4 * want)
            << "cone_k " << ck;
    }
}

// ---- Normal check and radius cap ----

TEST(PhotonMap, NormalCheckIgnoresPhotonsOnOtherSurfaces) {
    std::vector<abi::Photon> floor = jittered_floor(200, Vec3(1.0f), 3);
    std::vector<abi::Photon> all = floor;
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    for (int i = 0; i < 40000; ++i) {
        // A bright wall just beside the query (normal -x), and photons on the underside
        // of the floor (normal -z) at the same positions as floor photons would be.
        all.push_back(
            make_photon({0.505f, u(rng), u(rng) * 0.2f}, {-1, 0, 0}, Vec3(50.0f)));
        all.push_back(make_photon({u(rng), u(rng), 0.0f}, {0, 0, -1}, Vec3(50.0f)));
    }
    PhotonMap floor_map(floor), mixed(all);
    const size_t floor_count = floor.size();
    EstimateSettings s;
    s.k = 80;
    for (Vec3 x :
         {Vec3(0.5f, 0.5f, 0.0f), Vec3(0.49f, 0.3f, 0.0f), Vec3(0.3f, 0.7f, 0.0f)}) {
        for (const PhotonNeighbor& g : mixed.gather(x, {0, 0, 1}, s))
            EXPECT_LT(g.index, floor_count) << "a wall or underside photon was used";
        EXPECT_EQ(mixed.gather(x, {0, 0, 1}, s).size(), size_t(s.k));
        expect_rel_near(mixed.irradiance(x, {0, 0, 1}, s),
                        floor_map.irradiance(x, {0, 0, 1}, s), 1e-5, "floor only");
    }
    // A normal within 60 degrees of the stored one still counts (45 degrees here).
    Vec3 tilted = normalize(Vec3(1, 0, 1));
    expect_rel_near(mixed.irradiance({0.3f, 0.3f, 0.0f}, tilted, s),
                    floor_map.irradiance({0.3f, 0.3f, 0.0f}, {0, 0, 1}, s), 1e-5,
                    "45 degrees");
    // A normal 70 degrees off (dot 0.34) does not count: photons on a steep slope
    // through the same points leave the floor estimate unchanged.
    std::vector<abi::Photon> slope = floor;
    const Vec3 steep(std::sin(70 * float(kPi) / 180), 0, std::cos(70 * float(kPi) / 180));
    for (int i = 0; i < 40000; ++i)
        slope.push_back(make_photon({u(rng), u(rng), 0.0f}, steep, Vec3(50.0f)));
    PhotonMap sloped(slope);
    expect_rel_near(sloped.irradiance({0.5f, 0.5f, 0.0f}, {0, 0, 1}, s),
                    floor_map.irradiance({0.5f, 0.5f, 0.0f}, {0, 0, 1}, s), 1e-5,
                    "70 degrees");
    // Seen from the wall, only wall photons.
    for (const PhotonNeighbor& g : mixed.gather({0.505f, 0.5f, 0.1f}, {-1, 0, 0}, s)) {
        EXPECT_GE(g.index, floor_count);
        EXPECT_EQ(g.index % 2, floor_count % 2) << "an underside photon was used";
    }
}

TEST(PhotonMap, FewerThanKUsesMaxRadius) {
    std::vector<abi::Photon> ph;
    const float d[5] = {0.0f, 0.02f, 0.03f, 0.05f, 0.09f};
    for (int i = 0; i < 5; ++i)
        ph.push_back(
            make_photon({1.0f + d[i], 2.0f, 3.0f}, {0, 0, 1}, {1.0f, 0.5f, 0.25f}));
    // Beyond the cap: never counted, however many.
    for (int i = 0; i < 500; ++i)
        ph.push_back(
            make_photon({1.0f, 2.0f + 0.11f + i * 1e-3f, 3.0f}, {0, 0, 1}, Vec3(9.0f)));
    PhotonMap map(ph);
    EstimateSettings s;
    s.k = 100;
    s.max_radius = 0.1f;
    s.filter = PhotonFilter::None;
    const Vec3 x(1, 2, 3), n(0, 0, 1);
    EXPECT_EQ(map.gather(x, n, s).size(), 5u);
    const double area = kPi * 0.1 * 0.1;
    expect_rel_near(
        map.irradiance(x, n, s),
        Vec3(float(5 * 1.0 / area), float(5 * 0.5 / area), float(5 * 0.25 / area)), 1e-5,
        "none");
    s.filter = PhotonFilter::Cone;
    s.cone_k = 1.1f;
    double w = 0;
    for (float di : d) w += 1.0 - di / (1.1 * 0.1);
    double want = w / ((1.0 - 2.0 / 3.3) * area);
    EXPECT_NEAR(map.irradiance(x, n, s).x, want, 1e-5 * want);
    // Nothing within the cap at all: zero.
    EXPECT_EQ(map.irradiance({5, 5, 5}, n, s).x, 0.0f);
}

TEST(PhotonMap, EmptyMapReturnsZero) {
    EstimateSettings s;
    PhotonMap empty;
    PhotonMap from_empty(std::vector<abi::Photon>{});
    for (const PhotonMap* m : {&empty, &from_empty}) {
        Vec3 e = m->irradiance({0, 0, 0}, {0, 0, 1}, s);
        EXPECT_EQ(e.x, 0.0f);
        EXPECT_EQ(e.y, 0.0f);
        EXPECT_EQ(e.z, 0.0f);
        EXPECT_EQ(m->size(), 0u);
        EXPECT_TRUE(m->gather({0, 0, 0}, {0, 0, 1}, s).empty());
    }
    EXPECT_EQ(empty.memory_bytes(), 0u);
    // A moved-from map behaves as empty; the moved-to one keeps its photons.
    PhotonMap a(std::vector<abi::Photon>{make_photon({0, 0, 0}, {0, 0, 1}, Vec3(1.0f))});
    PhotonMap b(std::move(a));
    EXPECT_EQ(a.irradiance({0, 0, 0}, {0, 0, 1}, s).x,
              0.0f);  // NOLINT(bugprone-use-after-move)
    EXPECT_GT(b.irradiance({0, 0, 0}, {0, 0, 1}, s).x, 0.0f);
}

TEST(PhotonMap, ConcurrentQueriesMatchSerial) {
    PhotonMap map(jittered_floor(150, Vec3(1.0f), 21));
    std::vector<Vec3> queries;
    for (int i = 0; i < 400; ++i) queries.push_back({0.1f + 0.002f * i, 0.5f, 0.0f});
    EstimateSettings s;
    std::vector<float> serial, par(queries.size());
    for (Vec3 q : queries) serial.push_back(map.irradiance(q, {0, 0, 1}, s).x);
    auto work = [&](size_t first) {
        for (size_t i = first; i < queries.size(); i += 2)
            par[i] = map.irradiance(queries[i], {0, 0, 1}, s).x;
    };
    std::thread t0(work, 0), t1(work, 1);
    t0.join();
    t1.join();
    for (size_t i = 0; i < queries.size(); ++i) EXPECT_EQ(par[i], serial[i]) << i;
}

// The map stores its photons in the kd-tree's leaf order; every index it takes or
// returns is still the index in the photons as given.
TEST(PhotonMap, IndicesAreThoseOfThePhotonsAsGiven) {
    std::mt19937 rng(21);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<abi::Photon> ph;
    for (int i = 0; i < 5000; ++i)
        ph.push_back(make_photon({u(rng), u(rng), 0.0f}, {0, 0, 1}, Vec3(1.0f + i)));
    const PhotonMap map(ph);
    const std::vector<abi::Photon> every7 = map.every(7);
    ASSERT_EQ(every7.size(), (ph.size() + 6) / 7);
    for (size_t i = 0; i < every7.size(); ++i)  // power 1 + index tells them apart
        ASSERT_EQ(every7[i].power.x, ph[7 * i].power.x) << i;
    // A fixed-radius estimate at photon i leaving photon i out: the brute-force sum
    // over the others (and leaving it in differs by its own power).
    EstimateSettings s;
    s.filter = PhotonFilter::None;
    s.fixed_radius = 0.05f;
    for (uint32_t i : {0u, 17u, 2500u, 4999u}) {
        const Vec3 x(ph[i].position.x, ph[i].position.y, 0.0f);
        double sum = 0;
        for (uint32_t j = 0; j < ph.size(); ++j)
            if (j != i && dist2(x, ph[j]) < s.fixed_radius * s.fixed_radius)
                sum += ph[j].power.x;
        const double area = kPi * s.fixed_radius * s.fixed_radius;
        EXPECT_NEAR(map.irradiance(x, {0, 0, 1}, s, i).x, sum / area, 1e-5 * sum / area)
            << i;
        EXPECT_NEAR(map.irradiance(x, {0, 0, 1}, s).x, (sum + ph[i].power.x) / area,
                    1e-5 * sum / area)
            << i;
    }
}

TEST(PhotonMap, MemoryPerPhotonAtOneMillion) {
    std::mt19937 rng(99);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<abi::Photon> ph(1000000);
    for (abi::Photon& p : ph)
        p = make_photon({u(rng), u(rng), u(rng)}, {0, 0, 1}, Vec3(1e-6f));
    PhotonMap map(std::move(ph));
    const double per_photon = double(map.memory_bytes()) / map.size();
    std::printf("memory: %zu bytes for %zu photons = %.2f bytes/photon\n",
                map.memory_bytes(), map.size(), per_photon);
    // At least the records, the tree's uint32 index array and the stored-to-given
    // indices; at most the 48-byte budget.
    EXPECT_GE(per_photon, double(sizeof(abi::Photon) + 2 * sizeof(uint32_t)));
    EXPECT_LE(per_photon, 48.0);
}

// ---- Octahedral normal encoding ----

TEST(OctEncoding, RoundTripErrorBelow1e4) {
    std::vector<Vec3> dirs = {
        {1, 0, 0},  {-1, 0, 0},           {0, 1, 0}, {0, -1, 0}, {0, 0, 1},
        {0, 0, -1}, {-0.0f, -0.0f, -1.0f}};
    for (int sx : {-1, 1})
        for (int sy : {-1, 1})
            for (int sz : {-1, 0, 1}) dirs.push_back(normalize(Vec3(sx, sy, sz)));
    std::mt19937 rng(2024);
    for (int i = 0; i < 200000; ++i) dirs.push_back(random_unit(rng));
    double worst = 0;
    int lower = 0;
    for (Vec3 v : dirs) {
        Vec3 w = decode_oct(encode_oct(v));
        worst = std::max(worst, double(length(w - v)));
        ASSERT_LT(length(w - v), 1e-4f) << v.x << " " << v.y << " " << v.z;
        ASSERT_NEAR(length(w), 1.0f, 1e-6f);
        lower += v.z < 0;
    }
    std::printf("oct round trip: worst error %.3g over %zu directions\n", worst,
                dirs.size());
    EXPECT_GT(lower, 90000);  // both hemispheres covered
}

TEST(OctEncoding, CodesMatchTheKernelMapping) {
    // Fixed points of the mapping the kernels share, including sgn(0) = +1 on the fold.
    EXPECT_EQ(encode_oct({0, 0, 1}), 32768u | (32768u << 16));  // round(32767.5) = 32768
    EXPECT_EQ(encode_oct({0, 0, -1}), 0xffffffffu);             // folds onto (+1, +1)
    EXPECT_EQ(encode_oct({1, 0, 0}), 65535u | (32768u << 16));
    EXPECT_EQ(encode_oct({-1, 0, 0}), 0u | (32768u << 16));
    EXPECT_EQ(encode_oct({0, -1, 0}), 32768u | (0u << 16));
    // A half-way case: (px / 2 + 1/2) * 65535 is exactly 49152.5 in float, and round()
    // goes away from zero (49153) where rint() would give the even 49152. (|x|+|y|+|z|
    // is exactly 1, so px is this x.)
    const float px = 0x1.0005p-1f;
    EXPECT_EQ(encode_oct({px, 1.0f - px, 0.0f}) & 0xffffu, 49153u);
    Vec3 down = decode_oct(0xffffffffu);
    EXPECT_NEAR(down.z, -1.0f, 1e-6f);
    Vec3 x = decode_oct(0u | (32768u << 16));
    EXPECT_NEAR(x.x, -1.0f, 1e-4f);
}

}  // namespace
}  // namespace apm
