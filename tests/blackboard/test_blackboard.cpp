// The sharded, lock-striped blackboard under concurrent inserts, updates
// and reads: every count is exact afterwards.

#include "blackboard/blackboard.hpp"

#include <catch2/catch.hpp>
#include <tbb/parallel_for.h>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <limits>
#include <map>

using namespace smarticles;
using namespace smarticles::blackboard;

namespace {
field::Box unit_box() { return {glm::dvec3(-1.0), glm::dvec3(1.0)}; }
}  // namespace

TEST_CASE("Blackboard::key_of and voxel_box agree") {
    const Blackboard b(unit_box(), {64, 20});
    CHECK(b.voxel_size() == Approx(0.1));
    for (const glm::dvec3 p : {glm::dvec3(0.0), glm::dvec3(-0.99, 0.5, 0.73), glm::dvec3(0.999, -0.999, 0.001)}) {
        const VoxelKey k = b.key_of(p);
        CHECK(b.voxel_box(k).contains(p));
    }
    CHECK(b.key_of(glm::dvec3(0.0)) != b.key_of(glm::dvec3(0.11, 0.0, 0.0)));
    // Points far off, or not numbers (a field that overflowed), have keys
    // 2^30 voxels off: none the board holds, and no overflow (UBSan).
    const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
    CHECK(b.key_of({nan, 0.0, 0.0}) == VoxelKey{-(1 << 30), b.key_of(glm::dvec3(0.0)).j, b.key_of(glm::dvec3(0.0)).k});
    CHECK(b.key_of({1e300, -inf, inf}) == VoxelKey{1 << 30, -(1 << 30), 1 << 30});
    CHECK_FALSE(b.read(b.key_of({nan, nan, nan}), [](const Voxel&) {}));
    CHECK_THROWS_AS(Blackboard(unit_box(), {63, 20}), std::invalid_argument);
    CHECK_THROWS_AS(Blackboard(unit_box(), {64, 0}), std::invalid_argument);
    CHECK_THROWS_AS(Blackboard(field::Box{}, {64, 20}), std::invalid_argument);
}

TEST_CASE("Blackboard concurrent inserts and updates are exact") {
    const std::uint32_t shards = GENERATE(1u, 64u);
    const int threads = GENERATE(2, 8);
    CAPTURE(shards, threads);
    Blackboard b(unit_box(), {shards, 20});
    constexpr int kOps = 200000;
    // Every 4th op hits one hot voxel; the rest spread over 500 voxels.
    auto key_for = [](int i) { return i % 4 == 0 ? VoxelKey{3, 3, 3} : VoxelKey{i % 10, (i / 10) % 10, (i / 100) % 5}; };
    std::atomic<int> created{0}, reads_ok{0};
    tbb::global_control allow(tbb::global_control::max_allowed_parallelism, threads);
    tbb::task_arena arena(threads);
    arena.execute([&] {
        tbb::parallel_for(0, kOps, [&](int i) {
            const VoxelKey k = key_for(i);
            if (b.update(k, [&](Voxel& v) {
                    ++v.tallies.samples;
                    v.tallies.feature_points += static_cast<std::uint64_t>(i % 3);
                    if (i % 50 == 0) v.feature_points.push_back({glm::dvec3(i), FeatureKind::crease});
                }))
                ++created;
            if (i % 7 == 0)
                b.read(k, [&](const Voxel& v) { reads_ok += v.tallies.samples >= 1 && v.key == k; });
        });
    });
    std::map<VoxelKey, std::uint64_t> samples, features, points;
    for (int i = 0; i < kOps; ++i) {
        ++samples[key_for(i)];
        features[key_for(i)] += static_cast<std::uint64_t>(i % 3);
        points[key_for(i)] += i % 50 == 0;
    }
    CHECK(created == static_cast<int>(samples.size()));
    CHECK(b.size() == samples.size());
    CHECK(reads_ok == (kOps + 6) / 7);
    const auto keys = b.keys();
    REQUIRE(keys.size() == samples.size());
    CHECK(std::is_sorted(keys.begin(), keys.end()));
    for (const auto& entry : samples) {
        const VoxelKey k = entry.first;  // named, not bound: lambdas below capture it
        const std::uint64_t n = entry.second;
        CAPTURE(k.i, k.j, k.k);
        REQUIRE(b.read(k, [&](const Voxel& v) {
            CHECK(v.tallies.samples == n);
            CHECK(v.tallies.feature_points == features[k]);
            CHECK(v.feature_points.size() == points[k]);
            CHECK(v.id == Blackboard::voxel_id(k));
            CHECK(v.origin == b.voxel_origin(k));
        }));
    }
}

TEST_CASE("Blackboard::neighbourhood lists existing voxels within n") {
    Blackboard b(unit_box(), {8, 20});
    for (int i = 0; i < 6; ++i) b.update({i, 0, 0}, [](Voxel&) {});
    b.update({2, 2, 0}, [](Voxel&) {});
    const auto n1 = b.neighbourhood({2, 0, 0}, 1);
    CHECK(n1 == std::vector<VoxelKey>{{1, 0, 0}, {2, 0, 0}, {3, 0, 0}});
    const auto n2 = b.neighbourhood({2, 0, 0}, 2);
    CHECK(n2.size() == 6);  // 0..4 on the row and (2, 2, 0)
    CHECK_FALSE(b.update_existing({9, 9, 9}, [](Voxel&) {}));
    CHECK_FALSE(b.contains({9, 9, 9}));
}

TEST_CASE("Blackboard::find gives the voxel read() and update() reach, at an address that holds") {
    Blackboard b(unit_box(), {8, 20});
    CHECK(b.find({1, 2, 3}) == nullptr);
    b.update({1, 2, 3}, [](Voxel& v) { v.priority.phi = 0.25; });
    const Voxel* v = b.find({1, 2, 3});
    REQUIRE(v != nullptr);
    CHECK(v->key == VoxelKey{1, 2, 3});
    CHECK(v->priority.phi == 0.25);
    // Many more voxels (the shards' maps rehash): the address still holds,
    // and reads through it see the board's later updates.
    for (int i = 0; i < 2000; ++i) b.update({i % 20, (i / 20) % 20, i / 400}, [](Voxel&) {});
    b.update({1, 2, 3}, [](Voxel& w) { w.priority.phi = 0.5; });
    CHECK(b.find({1, 2, 3}) == v);
    CHECK(v->priority.phi == 0.5);
    CHECK(b.find({40, 40, 40}) == nullptr);
}

TEST_CASE("Voxel::add_gradient_direction tracks the largest angle") {
    Voxel v;
    v.add_gradient_direction({1, 0, 0});
    v.add_gradient_direction({0, 2, 0});
    CHECK(v.priority.theta == Approx(std::acos(0.0)));
    v.add_gradient_direction({-1, -1, 0});
    CHECK(v.priority.theta == Approx(3.0 * std::acos(-1.0) / 4.0));
}
