// An explorer on a torus (the iso-surface of a circle skeleton is exactly a
// torus): its history holds the curvature of every sample, against the
// closed form, and it identifies the two circles where the mean curvature
// changes sign as it walks across the tube.

#include "agents/explorer.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>
#include <vector>

using namespace smarticles;

namespace {

const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));
constexpr double kRing = 0.6;            // R, the circle skeleton's radius (in the xy-plane)
const double kTube = kIsoRadius * 1.0;   // r, the iso-surface's tube radius (support radius 1)

// Mean curvature of the torus with the outward normal, at a point whose
// tube angle is v: H = (R + 2r cos v) / (2r (R + r cos v)); K = cos v / (r (R + r cos v)).
struct TorusCurvature {
    double mean, gaussian;
};
TorusCurvature torus_curvature(const glm::dvec3& p) {
    const double rho = std::hypot(p.x, p.y);
    const double v = std::atan2(p.z, rho - kRing);
    const double c = std::cos(v);
    return {(kRing + 2.0 * kTube * c) / (2.0 * kTube * (kRing + kTube * c)), c / (kTube * (kRing + kTube * c))};
}


// A model seen from (0.2, 0.3, 5) and an explorer smarticle on it, with
// steps of `step` (0: half a voxel of a 20-voxel board).
field::Model seen_from_front(field::Model m) {
    m.camera.eye = {0.2, 0.3, 5.0};
    m.camera.target = {0, 0, 0};
    return m;
}
agents::TraceSettings explorer_settings(const blackboard::Blackboard& board, double step) {
    agents::TraceSettings ts;
    ts.step = step > 0.0 ? step : 0.5 * board.voxel_size();
    ts.precision = 1e-7;
    ts.flat_curvature = 0.02 / board.voxel_size();
    return ts;
}
struct ExplorerScene {
    explicit ExplorerScene(const test::TreeBuilder& b, double step = 0.0)
        : m(seen_from_front(b.model())), f(m), ev(f, field::Restriction::full), board(f.bounds(), {64, 20}),
          ts(explorer_settings(board, step)), explorer(m.camera, ts), sm(1, board, traced, ev) {
        sm.kind = blackboard::FeatureKind::user;
        sm.criteria.bounds = f.support();
        sm.criteria.max_steps = 10000;
    }
    /// The points of a kind the explorer identified (in the voxels' inboxes).
    [[nodiscard]] std::vector<glm::dvec3> identified(blackboard::FeatureKind kind) const {
        std::vector<glm::dvec3> out;
        for (const blackboard::VoxelKey& k : board.keys())
            board.read(k, [&](const blackboard::Voxel& v) {
                for (const auto& [order, fp] : v.inbox.points)
                    if (fp.kind == kind) out.push_back(fp.position);
            });
        return out;
    }
    field::Model m;
    field::Field f;
    field::Evaluator ev;
    blackboard::Blackboard board;
    agents::TracedIndex traced{1.0};
    agents::TraceSettings ts;
    agents::Explorer explorer;
    agents::Smarticle sm;
};

}  // namespace

TEST_CASE("an explorer's history holds curvature; it identifies the zeros of H across a torus") {
    test::TreeBuilder b;
    b.circle({0, 0, 0}, {0, 0, 1}, kRing, 1.0);
    ExplorerScene scene(b);
    auto& [m, f, ev, board, traced, ts, explorer, sm] = scene;

    // The explorer follows the horizontal plane through its start, y = 0,
    // which holds the torus's axis: from the outer equator it walks around
    // the tube's cross-section, v from 0 both ways.
    const glm::dvec3 start(kRing + 0.9 * kTube, 0.0, 0.0);
    explorer.explore(sm, start, 4.0 * kTube);
    const auto& h = sm.history();
    REQUIRE(h.size() > 20);
    double worst_h = 0.0, worst_k = 0.0;
    for (const auto& s : h) {
        const TorusCurvature c = torus_curvature(s.position);
        worst_h = std::max(worst_h, std::abs(s.mean_curvature - c.mean));
        worst_k = std::max(worst_k, std::abs(s.gaussian_curvature - c.gaussian));
    }
    CAPTURE(h.size(), worst_h, worst_k);
    CHECK(worst_h < 1e-5);  // central differences of the analytic gradient
    CHECK(worst_k < 1e-5);

    // H = 0 where cos v = −R / 2r (the inner side of the tube).
    // What it identified it wrote into the voxels' inboxes.
    const std::vector<glm::dvec3> zeros = scene.identified(blackboard::FeatureKind::curvature);
    CAPTURE(zeros.size());
    REQUIRE(!zeros.empty());
    for (const glm::dvec3& z : zeros) {
        const double rho = std::hypot(z.x, z.y);
        const double v = std::atan2(z.z, rho - kRing);
        CHECK(std::cos(v) == Approx(-kRing / (2.0 * kTube)).margin(0.02));
        CHECK(std::hypot(rho - kRing, z.z) == Approx(kTube).margin(1e-3));  // on the surface, up to the chord
    }
}

TEST_CASE("an explorer searches for a discontinuity only where the curvature does not explain the turn") {
    // Around a small ball each half step turns the normal by about 14°, more
    // than the 7.5° at which a step may straddle a discontinuity; the
    // Hessians at the step's ends predict that turn, so no search runs and
    // a step costs its surface correction alone. Across two such balls'
    // union the path meets their crease circle: there the normals turn by
    // the dihedral angle more, the search runs and the explorer identifies
    // a crease point on the circle. Three offsets of the second ball.
    const double R = 0.44, r = kIsoRadius * R;  // surface radius 0.2
    for (const double gap : {0.15, 0.2, 0.25}) {
        CAPTURE(gap);
        for (const bool two : {false, true}) {
            CAPTURE(two);
            test::TreeBuilder b;
            const auto a = b.point({0, 0, 0}, R);
            if (two) b.op(field::NodeKind::union_, {a, b.point({gap, 0, 0.05}, R)});
            ExplorerScene scene(b, 0.1);  // the explorer's half step turns 0.05 / 0.2 rad
            auto& [m, f, ev, board, traced, ts, explorer, sm] = scene;
            // From the far side of ball a, around it in the plane y = 0.
            explorer.explore(sm, {-r, 0.0, 0.0}, 2.0 * std::numbers::pi * r);
            const std::size_t steps = sm.history().size();
            REQUIRE(steps > 20);
            const std::vector<glm::dvec3> creases = scene.identified(blackboard::FeatureKind::crease);
            const double per_step = static_cast<double>(ev.evaluations()) / static_cast<double>(steps);
            CAPTURE(steps, ev.evaluations(), per_step, creases.size());
            if (!two) {
                CHECK(creases.empty());
                // Measured 3.9; 4.9 with a first-order prediction, 10.6 with a
                // search at every straddling step.
                CHECK(per_step <= 5.0);
            } else {
                REQUIRE(!creases.empty());
                // On both spheres: |x| = r and |x − c| = r.
                for (const glm::dvec3& p : creases) {
                    CHECK(glm::length(p) == Approx(r).margin(1e-5));
                    CHECK(glm::length(p - glm::dvec3(gap, 0, 0.05)) == Approx(r).margin(1e-5));
                }
            }
        }
    }
}

TEST_CASE("an explorer that cannot get away from a groove's crease ends its walk") {
    // Two balls' union, the explorer started on their crease circle where
    // it is vertical: its plane's contour runs straight across the groove,
    // and each step's surface correction falls back onto the crease point
    // it started from. A step that goes nowhere ends the walk (before, the
    // explorer stood there until its step limit: 10 000 steps here).
    for (const double half : {0.2, 0.3, 0.4}) {
        CAPTURE(half);
        test::TreeBuilder b;
        b.op(field::NodeKind::union_, {b.point({-half, 0, 0}, 1.0), b.point({half, 0, 0}, 1.0)});
        ExplorerScene scene(b);
        auto& [m, f, ev, board, traced, ts, explorer, sm] = scene;
        const double rho = std::sqrt(kIsoRadius * kIsoRadius - half * half);
        const double length = 4.0 * ts.step;
        explorer.explore(sm, {0.0, 0.0, rho}, length);
        const std::size_t steps = sm.history().size();
        CAPTURE(steps, ev.evaluations());
        // Each way about length / (half a step) at most (the steps along the
        // surface may be a little shorter), and the start: measured 11, 20
        // and 20.
        CHECK(steps <= 24);
    }
}
