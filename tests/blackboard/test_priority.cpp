// The seed's worked example (Table 3.3) against eqs 3.1–3.6 as SPEC §2.4
// reads them: every entry that follows from the equations, to the printed
// precision, and the values SPEC §2.4 derives where the table is
// inconsistent.

#include "blackboard/blackboard.hpp"
#include "blackboard/priority.hpp"

#include <catch2/catch.hpp>

#include <random>
#include <vector>

using namespace smarticles;
using namespace smarticles::blackboard;

namespace {

// Table 3.3 inputs. The neighbourhood's maxima: 4 corners inside (ψᶜ 1.0),
// gradient divergence 1.239, LOD 1.0; samples 6 before tracing, 149 after.
NeighbourhoodMaxima maxima(double samples) {
    // Built from a neighbourhood that holds these maxima, as the manager does.
    std::vector<WorkloadInput> hood = {
        {4, 1.239, 0.5, 0, 0},
        {2, 0.3, 0.5, 0, static_cast<std::uint64_t>(samples)},
    };
    return neighbourhood_maxima(hood);
}

WorkloadInput orange(bool after) { return {4, 0.789, 0.5, after ? 7u : 0u, after ? 70u : 6u}; }
WorkloadInput red(bool after) { return {2, 0.861, 0.5, after ? 9u : 0u, after ? 149u : 4u}; }

}  // namespace

TEST_CASE("corner_workload follows Table 3.2") {
    CHECK(corner_workload(0) == 0.0);
    CHECK(corner_workload(1) == 0.25);
    CHECK(corner_workload(7) == 0.25);
    CHECK(corner_workload(2) == 0.5);
    CHECK(corner_workload(6) == 0.5);
    CHECK(corner_workload(3) == 0.75);
    CHECK(corner_workload(5) == 0.75);
    CHECK(corner_workload(4) == 1.0);
    CHECK(corner_workload(8) == 0.0);
}

TEST_CASE("compute_priority reproduces Table 3.3") {
    const NeighbourhoodMaxima before = maxima(6), after = maxima(149);
    REQUIRE(before.psi_c == 1.0);
    REQUIRE(before.theta == 1.239);
    REQUIRE(before.psi_d == 1.0);

    SECTION("orange voxel before tracing") {
        const PriorityTerms p = compute_priority(orange(false), before);
        CHECK(p.psi_c == 1.0);
        CHECK(p.psi_g == Approx(0.637).margin(5e-4));
        CHECK(p.psi_d == 0.5);
        CHECK(p.psi == Approx(0.712).margin(5e-4));
        CHECK(p.sigma == Approx(1.0).margin(5e-4));
        CHECK(p.phi == Approx(0.0).margin(5e-4));
    }
    SECTION("red voxel before tracing") {
        const PriorityTerms p = compute_priority(red(false), before);
        CHECK(p.psi_c == 0.5);
        CHECK(p.psi_g == Approx(0.695).margin(5e-4));
        CHECK(p.psi == Approx(0.565).margin(5e-4));
        CHECK(p.sigma == Approx(0.667).margin(5e-4));
        // Printed 0.565; eq 3.6 as SPEC §2.4 reads it gives ψ − ψ·σ.
        CHECK(p.phi == Approx(0.188).margin(5e-4));
    }
    SECTION("orange voxel after tracing") {
        const PriorityTerms p = compute_priority(orange(true), after);
        CHECK(p.sigma_g == Approx(0.005).margin(5e-4));  // 0.637 / 2⁷
        CHECK(p.sigma == Approx(0.470).margin(5e-4));
        // Printed ψ′ 0.335 and Φ 0.157; eq 3.5 gives 0.502, so Φ = 0.266.
        CHECK(p.psi_prime == Approx(0.502).margin(5e-4));
        CHECK(p.phi == Approx(0.266).margin(5e-4));
        CHECK(p.psi == Approx(0.712).margin(5e-4));  // the workload itself is unchanged
    }
    SECTION("red voxel after tracing") {
        const PriorityTerms p = compute_priority(red(true), after);
        CHECK(p.sigma_g == Approx(0.695 / 512.0).margin(5e-5));  // printed 0.005; 0.695 / 2⁹
        CHECK(p.psi_prime == Approx(0.334).margin(5e-4));
        CHECK(p.sigma == Approx(1.0).margin(5e-4));
        CHECK(p.phi == Approx(0.0).margin(5e-4));
    }
    SECTION("the order of the two voxels reverses after tracing (§3.5.4)") {
        CHECK(compute_priority(orange(false), before).phi < compute_priority(red(false), before).phi);
        CHECK(compute_priority(orange(true), after).phi > compute_priority(red(true), after).phi);
    }
}

TEST_CASE("compute_priority without features is eq 3.6 as printed") {
    // μ = 0: σᵍ = ψᵍ, so ψ′ = ψ and Φ = ψ − ψ·σ.
    const NeighbourhoodMaxima m = maxima(10);
    const WorkloadInput v{3, 0.5, 0.25, 0, 5};
    const PriorityTerms p = compute_priority(v, m);
    CHECK(p.psi_prime == Approx(p.psi));
    CHECK(p.phi == Approx(p.psi - p.psi * p.sigma));
}

TEST_CASE("update_priorities takes each voxel's maxima over its own neighbourhood") {
    // A sparse random board: the separable maxima over a dense grid must
    // give, to the last bit, what the cube of neighbours gives voxel by voxel.
    const field::Box bounds{glm::dvec3(0.0), glm::dvec3(1.0)};
    for (const int n : {1, 3}) {
        CAPTURE(n);
        Blackboard board(bounds, {64, 20});
        std::mt19937 rng(static_cast<unsigned>(40 + n));
        std::uniform_int_distribution<int> coord(0, 19), corners(0, 8), count(0, 50);
        std::uniform_real_distribution<double> angle(0.0, 3.0);
        std::vector<VoxelKey> keys;
        for (int q = 0; q < 600; ++q) {
            const VoxelKey k{coord(rng), coord(rng), coord(rng)};
            board.update(k, [&](Voxel& v) {
                v.corners_inside = corners(rng);
                v.priority.theta = angle(rng);
                v.tallies.samples = static_cast<std::uint64_t>(count(rng));
                v.tallies.feature_points = static_cast<std::uint64_t>(count(rng) % 4);
            });
        }
        keys = board.keys();
        std::vector<PriorityTerms> expected;
        for (const VoxelKey& k : keys) {
            std::vector<WorkloadInput> hood;
            for (const VoxelKey& q : board.neighbourhood(k, n))
                board.read(q, [&](const Voxel& v) { hood.push_back(workload_input(v)); });
            WorkloadInput self;
            board.read(k, [&](const Voxel& v) { self = workload_input(v); });
            expected.push_back(compute_priority(self, neighbourhood_maxima(hood)));
        }
        update_priorities(board, keys, n);
        std::size_t same = 0;
        for (std::size_t i = 0; i < keys.size(); ++i)
            board.read(keys[i], [&](const Voxel& v) {
                same += v.priority.phi == expected[i].phi && v.priority.psi == expected[i].psi &&
                        v.priority.sigma == expected[i].sigma && v.priority.psi_g == expected[i].psi_g;
            });
        CHECK(same == keys.size());
        CHECK(keys.size() > 400);
    }
}

TEST_CASE("updating the neighbourhoods of the changed voxels gives what updating every voxel gives") {
    // Two equal random boards, every voxel updated; then the same few
    // voxels' inputs change on both. One board updates every voxel again,
    // the other only within_neighbourhoods of the changed ones: every
    // voxel's terms agree to the last bit. The voxels just outside the
    // neighbourhoods are needed: with radius n − 1 some differ. About 880
    // voxels: five cubes of radius 1 or 2 are fewer (the cubes are listed),
    // five of radius 3 more (the whole board is).
    const field::Box bounds{glm::dvec3(0.0), glm::dvec3(1.0)};
    for (const unsigned seed : {3u, 8u, 21u})
        for (const int n : {1, 3}) {
            CAPTURE(seed, n);
            auto build = [&](Blackboard& board) {
                std::mt19937 rng(seed);
                std::uniform_int_distribution<int> coord(0, 15), corners(0, 8), count(0, 50);
                std::uniform_real_distribution<double> angle(0.0, 3.0);
                for (int q = 0; q < 1000; ++q)
                    board.update(VoxelKey{coord(rng), coord(rng), coord(rng)}, [&](Voxel& v) {
                        v.corners_inside = corners(rng);
                        v.priority.theta = angle(rng);
                        v.tallies.samples = static_cast<std::uint64_t>(count(rng));
                    });
                const std::vector<VoxelKey> all = board.keys();
                update_priorities(board, all, n);
                // A few voxels get work done: more samples and feature points.
                std::vector<VoxelKey> changed;
                for (std::size_t i = 0; i < all.size(); i += all.size() / 5) {
                    board.update(all[i], [&](Voxel& v) {
                        v.tallies.samples += 400;
                        v.tallies.feature_points += 3;
                        v.priority.theta += 2.0;
                    });
                    changed.push_back(all[i]);
                }
                return changed;
            };
            Blackboard full(bounds, {64, 16}), local(bounds, {64, 16}), short_reach(bounds, {64, 16}),
                around(bounds, {64, 16}), spread(bounds, {64, 16});
            build(full);
            const std::vector<VoxelKey> changed = build(local);
            build(short_reach);
            build(around);
            build(spread);
            update_priorities(full, full.keys(), n);
            update_priorities(local, within_neighbourhoods(local, changed, n), n);
            update_priorities(short_reach, within_neighbourhoods(short_reach, changed, n - 1), n);
            // The dense grid's way, with a changed key no voxel has (the
            // existing voxels around it take new terms all the same).
            std::vector<VoxelKey> changed_and_absent = changed;
            changed_and_absent.push_back({17, 17, 17});
            update_priorities_around(around, changed_and_absent, n);
            // A key so far out that the dense grid would be too large: the
            // voxel-by-voxel way.
            changed_and_absent.push_back({600, -600, 600});
            update_priorities_around(spread, changed_and_absent, n);
            std::size_t same = 0, same_short = 0, same_around = 0, same_spread = 0;
            const std::vector<VoxelKey> keys = full.keys();
            for (const VoxelKey& k : keys) {
                PriorityTerms a, b, c, d, e;
                full.read(k, [&](const Voxel& v) { a = v.priority; });
                local.read(k, [&](const Voxel& v) { b = v.priority; });
                short_reach.read(k, [&](const Voxel& v) { c = v.priority; });
                around.read(k, [&](const Voxel& v) { d = v.priority; });
                spread.read(k, [&](const Voxel& v) { e = v.priority; });
                same += a.phi == b.phi && a.psi == b.psi && a.sigma == b.sigma && a.psi_g == b.psi_g;
                same_short += a.phi == c.phi && a.psi == c.psi && a.sigma == c.sigma && a.psi_g == c.psi_g;
                same_around += a.phi == d.phi && a.psi == d.psi && a.sigma == d.sigma && a.psi_g == d.psi_g;
                same_spread += a.phi == e.phi && a.psi == e.psi && a.sigma == e.sigma && a.psi_g == e.psi_g;
            }
            CHECK(same == keys.size());
            CHECK(same_around == keys.size());
            CHECK(same_spread == keys.size());
            CHECK(same_short < keys.size());
            CHECK(keys.size() > 800);
        }
}

TEST_CASE("update_priorities_around with held maxima gives every round's terms as a full update does") {
    // Rounds of work on a board of random voxels: each round a few voxels
    // gain samples, gradient angle and feature points; one round a voxel
    // appears beyond every voxel so far, one round an input shrinks. A
    // board updated with a scratch that holds its maxima, one updated
    // without, and one whose every voxel is updated afresh agree to the bit.
    const field::Box bounds{glm::dvec3(0.0), glm::dvec3(1.0)};
    for (const unsigned seed : {2u, 5u, 13u})
        for (const int n : {1, 3}) {
            CAPTURE(seed, n);
            Blackboard held(bounds, {64, 16}), plain(bounds, {64, 16}), full(bounds, {64, 16});
            Blackboard* boards[] = {&held, &plain, &full};
            std::mt19937 rng(seed);
            std::uniform_int_distribution<int> coord(0, 15), corners(0, 8), count(0, 50);
            std::uniform_real_distribution<double> angle(0.0, 3.0);
            for (int q = 0; q < 800; ++q) {
                const VoxelKey k{coord(rng), coord(rng), coord(rng)};
                const int c = corners(rng);
                const double a = angle(rng);
                const auto m = static_cast<std::uint64_t>(count(rng));
                for (Blackboard* b : boards)
                    b->update(k, [&](Voxel& v) {
                        v.corners_inside = c;
                        v.priority.theta = a;
                        v.tallies.samples = m;
                    });
            }
            for (Blackboard* b : boards) update_priorities(*b, b->keys(), n);
            PriorityScratch scratch;
            std::size_t checked = 0;
            for (int round = 0; round < 8; ++round) {
                CAPTURE(round);
                const std::vector<VoxelKey> keys = held.keys();
                std::vector<VoxelKey> changed;
                for (int q = 0; q < 6; ++q) changed.push_back(keys[rng() % keys.size()]);
                if (round == 4) changed.push_back({40, 3, 3});  // beyond the held grid
                const std::uint64_t more = rng() % 300;
                const double turn = angle(rng);
                for (const VoxelKey& k : changed)
                    for (Blackboard* b : boards)
                        b->update(k, [&](Voxel& v) {
                            v.tallies.samples = round == 6 ? v.tallies.samples / 2 : v.tallies.samples + more;
                            v.tallies.feature_points += 1;
                            v.priority.theta = std::max(v.priority.theta, turn);
                        });
                update_priorities_around(held, changed, n, &scratch);
                update_priorities_around(plain, changed, n);
                update_priorities(full, full.keys(), n);
                for (const VoxelKey& k : full.keys()) {
                    PriorityTerms a, b, c;
                    held.read(k, [&](const Voxel& v) { a = v.priority; });
                    plain.read(k, [&](const Voxel& v) { b = v.priority; });
                    full.read(k, [&](const Voxel& v) { c = v.priority; });
                    const bool same = a.phi == c.phi && a.psi == c.psi && a.sigma == c.sigma && a.psi_g == c.psi_g;
                    const bool same_plain = b.phi == c.phi && b.psi == c.psi && b.sigma == c.sigma && b.psi_g == c.psi_g;
                    CHECK(same);
                    CHECK(same_plain);
                    ++checked;
                }
            }
            CHECK(checked > 8 * 700);
            // Built at the first update, again where the new voxel left the
            // grid and where an input shrank: the other rounds raised the
            // maxima held.
            CHECK(scratch.held.builds == 3);
        }
}
