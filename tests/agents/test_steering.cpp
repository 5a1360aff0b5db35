// Steering and flocking (§5.4, §5.5): strokes along flow fields, planes,
// wander and seek paths on spheres and tori, against closed-form geometry;
// the constrained behaviour's ends at a region's boundary; the flocking
// forces' effect on a flock; centroid strokes and the pairs between paths.

#include "agents/flocking.hpp"
#include "agents/steering.hpp"
#include "tests/util/sphere_geometry.hpp"
#include "tests/util/tree_builder.hpp"

#include "tests/util/agent_scene.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <numbers>

using namespace smarticles;
using agents::SteeringSettings;
using agents::Termination;
using blackboard::StrokeDirection;

namespace {

const double kIsoRadius = std::sqrt(1.0 - std::cbrt(0.5));  // iso radius of a point primitive of radius 1
constexpr double kStep = 0.05;

/// The model seen from `eye`, towards the origin.
field::Model looking(field::Model m, const glm::dvec3& eye) {
    m.camera.eye = eye;
    m.camera.target = {0, 0, 0};
    return m;
}

struct Scene : test::AgentScene {
    explicit Scene(field::Model m, glm::dvec3 eye = {0.3, 0.4, 5.0}) : AgentScene(looking(std::move(m), eye)) {}
    double residual(const glm::dvec3& p) const {
        field::Evaluator e(*field, field::Restriction::full);
        return std::abs(e.value(p) - field->iso());
    }
};

agents::TraceSettings trace_settings() {
    agents::TraceSettings ts;
    ts.step = kStep;
    return ts;
}

SteeringSettings settings(StrokeDirection d) {
    SteeringSettings s;
    s.direction = d;
    s.step = kStep;
    return s;
}

// A stroke through the smarticle's loop, as the engine runs a "stroke" task.
agents::TraceOutcome stroke(Scene& s, const SteeringSettings& st, const glm::dvec3& seed, std::uint64_t rng = 1) {
    const agents::TraceSettings ts = trace_settings();
    agents::Smarticle sm(1, *s.board, s.traced, *s.ev);
    sm.kind = blackboard::FeatureKind::user;
    sm.sample_curvature = false;
    sm.criteria.bounds = s.field->support();
    agents::Team team({&sm});
    const auto b = agents::Steering(s.model.camera, ts, st).behaviour(rng);
    return agents::run_team(team, *b, seed);
}

std::vector<glm::dvec3> positions(const std::vector<agents::SurfacePoint>& points) {
    std::vector<glm::dvec3> out;
    for (const auto& p : points) out.push_back(p.position);
    return out;
}

// A flock of n: each member's path (its history), in order.
struct FlockRun {
    std::vector<std::vector<glm::dvec3>> paths;
    agents::TraceOutcome outcome;
};
FlockRun flock(Scene& s, const SteeringSettings& st, std::size_t n, const glm::dvec3& seed, std::uint64_t rng = 1) {
    const agents::TraceSettings ts = trace_settings();
    std::vector<std::unique_ptr<agents::Smarticle>> members;
    std::vector<agents::Smarticle*> raw;
    for (std::size_t i = 0; i < n; ++i) {
        members.push_back(std::make_unique<agents::Smarticle>(i + 1, *s.board, s.traced, *s.ev));
        members.back()->kind = blackboard::FeatureKind::user;
        members.back()->sample_curvature = false;
        members.back()->criteria.bounds = s.field->support();
        raw.push_back(members.back().get());
    }
    agents::Team team(raw);
    const auto b = agents::Flocking(s.model.camera, ts, st).behaviour(rng);
    FlockRun out;
    out.outcome = agents::run_team(team, *b, seed);
    for (const auto& m : members) {
        std::vector<glm::dvec3> path;
        for (const auto& h : m->history()) path.push_back(h.position);
        out.paths.push_back(std::move(path));
    }
    return out;
}

field::Model sphere(double radius = 2.0) {
    test::TreeBuilder b;
    b.point({0, 0, 0}, radius);
    return b.model();
}

field::Model sphere_union() {
    test::TreeBuilder b;
    b.op(field::NodeKind::union_, {b.point({-0.3, 0, 0}, 1.0), b.point({0.35, 0.1, 0.05}, 1.0)});
    return b.model();
}

// The torus of a circle skeleton (ring R in the xy-plane, support radius
// 1): an exact torus of tube r. Its principal directions: around the tube
// (curvature 1/r, the larger: k1) and around the ring (cos v / (R + r cos v): k2).
constexpr double kRing = 0.6;
const double kTube = kIsoRadius;
field::Model torus() {
    test::TreeBuilder b;
    b.circle({0, 0, 0}, {0, 0, 1}, kRing, 1.0);
    return b.model();
}
glm::dvec3 on_torus(double phi, double v) {
    const glm::dvec3 radial(std::cos(phi), std::sin(phi), 0.0);
    return kRing * radial + kTube * (std::cos(v) * radial + std::sin(v) * glm::dvec3(0, 0, 1));
}
glm::dvec3 around_ring(const glm::dvec3& p) { return glm::normalize(glm::dvec3(-p.y, p.x, 0.0)); }
glm::dvec3 around_tube(const glm::dvec3& p) {
    const glm::dvec3 c = kRing * glm::normalize(glm::dvec3(p.x, p.y, 0.0));
    return glm::normalize(glm::cross(p - c, around_ring(p)));
}

double degrees(double radians) { return radians * 180.0 / std::numbers::pi; }

double angle(const glm::dvec3& a, const glm::dvec3& b) {
    return std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0, 1.0));
}

// The plane of a path-following stroke, from the camera alone: through p0,
// holding the view vector there and the camera's right / up / diagonal.
glm::dvec3 plane_normal(const field::Camera& cam, const glm::dvec3& p0, StrokeDirection d) {
    const glm::dvec3 f = glm::normalize(cam.target - cam.eye);
    const glm::dvec3 right = glm::normalize(glm::cross(f, cam.up)), up = glm::cross(right, f);
    const glm::dvec3 s = d == StrokeDirection::horizontal ? right
                         : d == StrokeDirection::vertical ? up
                                                          : glm::normalize(right + up);
    return glm::normalize(glm::cross(glm::normalize(p0 - cam.eye), s));
}

double mean_nearest(const std::vector<std::vector<glm::dvec3>>& paths, std::size_t step) {
    double sum = 0.0;
    for (std::size_t i = 0; i < paths.size(); ++i) {
        double best = 1e300;
        for (std::size_t j = 0; j < paths.size(); ++j)
            if (j != i) best = std::min(best, glm::length(paths[i][step] - paths[j][step]));
        sum += best;
    }
    return sum / static_cast<double>(paths.size());
}

// Angular standard deviation of the members' headings at a step (from
// step to step + 1), about their mean heading.
double heading_spread(const std::vector<std::vector<glm::dvec3>>& paths, std::size_t step) {
    glm::dvec3 mean(0.0);
    std::vector<glm::dvec3> h;
    for (const auto& p : paths) {
        h.push_back(glm::normalize(p[step + 1] - p[step]));
        mean += h.back();
    }
    double sum = 0.0;
    for (const glm::dvec3& d : h) sum += std::pow(angle(d, mean), 2);
    return std::sqrt(sum / static_cast<double>(h.size()));
}

}  // namespace

TEST_CASE("Steering: every stroke point lies on the surface for every direction") {
    const StrokeDirection directions[] = {StrokeDirection::principal1, StrokeDirection::principal2,
                                          StrokeDirection::contour,    StrokeDirection::horizontal,
                                          StrokeDirection::vertical,   StrokeDirection::diagonal,
                                          StrokeDirection::wander,     StrokeDirection::seek,
                                          StrokeDirection::between};
    struct Case {
        const char* name;
        field::Model model;
        std::vector<glm::dvec3> seeds;
        glm::dvec3 target;
    };
    const Case cases[] = {
        {"sphere union", sphere_union(), {{-0.3, 0.1, 0.5}, {0.4, 0.3, 0.3}, {0.1, -0.3, 0.3}}, {0.5, -0.1, 0.3}},
        {"torus", torus(), {on_torus(0.3, 0.4), on_torus(2.0, -1.2), on_torus(4.0, 2.6)}, on_torus(1.0, 1.0)},
    };
    for (const Case& c : cases)
        for (const StrokeDirection d : directions) {
            Scene s(c.model);
            SteeringSettings st = settings(d);
            st.target = c.target;
            st.max_steps = d == StrokeDirection::seek || d == StrokeDirection::between ? 200 : 30;
            for (const glm::dvec3& seed : c.seeds) {
                const agents::TraceOutcome out = stroke(s, st, seed);
                CAPTURE(c.name, blackboard::to_string(d), seed.x, seed.y, seed.z, out.points.size(),
                        agents::to_string(out.forward), agents::to_string(out.backward));
                CHECK(out.points.size() >= 4);
                double worst = 0.0;
                for (const auto& p : out.points) worst = std::max(worst, s.residual(p.position));
                CHECK(worst <= 1e-4);
                // Steps of about v_max; no jump.
                for (std::size_t i = 1; i < out.points.size(); ++i)
                    CHECK(glm::length(out.points[i].position - out.points[i - 1].position) < 1.5 * kStep);
            }
        }
}

TEST_CASE("Steering: principal strokes on a torus follow its lines of curvature") {
    // k1 = 1/r around the tube, k2 = cos v / (R + r cos v) around the ring.
    Scene s(torus());
    const std::pair<double, double> starts[] = {{0.2, 0.3}, {1.0, 1.2}, {2.2, 2.5}, {3.5, -2.0}, {5.0, -0.7}};
    for (const StrokeDirection d : {StrokeDirection::principal1, StrokeDirection::principal2})
        for (const auto& [phi, v] : starts) {
            SteeringSettings st = settings(d);
            st.max_normal_angle = 0.0;
            const agents::TraceOutcome out = stroke(s, st, on_torus(phi, v));
            CAPTURE(blackboard::to_string(d), phi, v, out.points.size());
            REQUIRE(out.points.size() == 61);  // 30 steps each way
            double worst = 0.0;
            for (std::size_t i = 1; i < out.points.size(); ++i) {
                const glm::dvec3 a = out.points[i - 1].position, b = out.points[i].position;
                const glm::dvec3 m = 0.5 * (a + b);
                const glm::dvec3 expected = d == StrokeDirection::principal1 ? around_tube(m) : around_ring(m);
                worst = std::max(worst, degrees(std::acos(std::min(1.0, std::abs(glm::dot(glm::normalize(b - a), expected))))));
            }
            CAPTURE(worst);
            CHECK(worst < 5.0);
            // One stroke through its seed: it neither folds back there nor
            // anywhere else (the directions are oriented step to step).
            double fold = 0.0;
            for (std::size_t i = 2; i < out.points.size(); ++i)
                fold = std::max(fold, angle(out.points[i - 1].position - out.points[i - 2].position,
                                            out.points[i].position - out.points[i - 1].position));
            CAPTURE(degrees(fold));
            CHECK(degrees(fold) < 45.0);  // the lines of curvature bend by at most 12° a step here
        }
}

TEST_CASE("Steering: plane paths stay within the tolerance of their plane") {
    // A tilted ellipsoid-like blend, so that the surface's normal leans out
    // of the planes and surface correction alone drifts off them.
    test::TreeBuilder b;
    b.op(field::NodeKind::blend, {b.point({-0.25, -0.1, 0}, 1.0), b.point({0.25, 0.15, 0.1}, 1.0)});
    Scene s(b.model());
    for (const StrokeDirection d : {StrokeDirection::horizontal, StrokeDirection::vertical, StrokeDirection::diagonal})
        for (const glm::dvec3& seed : {glm::dvec3(-0.2, 0.3, 0.5), glm::dvec3(0.3, -0.2, 0.4), glm::dvec3(0.1, 0.1, 0.6)})
            for (const double tau : {0.0, 0.002}) {
                SteeringSettings st = settings(d);
                st.tolerance = tau;
                st.max_normal_angle = 0.0;
                st.max_steps = 40;
                const agents::TraceOutcome out = stroke(s, st, seed);
                const double limit = tau > 0.0 ? tau : 0.25 * kStep;
                const glm::dvec3 p0 = agents::correct_to_surface(*s.ev, seed, 12).position;
                const glm::dvec3 n = plane_normal(s.model.camera, p0, d);
                double worst = 0.0;
                for (const auto& p : out.points) worst = std::max(worst, std::abs(glm::dot(n, p.position - p0)));
                CAPTURE(blackboard::to_string(d), seed.x, seed.y, tau, out.points.size(), worst);
                CHECK(out.points.size() >= 40);
                CHECK(worst <= limit + 1e-9);
                double off = 0.0;
                for (const auto& p : out.points) off = std::max(off, s.residual(p.position));
                CHECK(off <= 1e-6);
            }
}

TEST_CASE("Steering: seek reaches its target within a step") {
    Scene s(torus());
    const glm::dvec3 target = agents::correct_to_surface(*s.ev, on_torus(1.0, 0.8), 12).position;
    for (const auto& [phi, v] : {std::pair{0.0, 0.0}, std::pair{0.4, 1.6}, std::pair{1.9, 0.2}, std::pair{1.2, -0.9}}) {
        SteeringSettings st = settings(StrokeDirection::seek);
        st.target = target;
        st.max_normal_angle = 0.0;
        st.max_steps = 100;
        const agents::TraceOutcome out = stroke(s, st, on_torus(phi, v));
        CAPTURE(phi, v, out.points.size(), agents::to_string(out.forward));
        CHECK(out.forward == Termination::done);
        CHECK(out.backward == Termination::none);  // one way only
        REQUIRE(out.points.size() >= 3);
        CHECK(glm::length(out.points.back().position - target) < 1e-9);  // landed on it
        // It landed from the first point within a step of the target.
        CHECK(glm::length(out.points[out.points.size() - 2].position - target) <= kStep);
        CHECK(glm::length(out.points[out.points.size() - 3].position - target) > kStep);
        for (std::size_t i = 1; i < out.points.size(); ++i)
            CHECK(glm::length(out.points[i].position - out.points[i - 1].position) <= kStep * 1.01);
    }
}

TEST_CASE("Steering: wander is reproducible from its seed") {
    Scene s(sphere());
    SteeringSettings st = settings(StrokeDirection::wander);
    st.max_normal_angle = 0.0;
    st.max_steps = 25;
    const glm::dvec3 seed(0.1, 0.2, 0.9);
    const auto a = positions(stroke(s, st, seed, 7).points), b = positions(stroke(s, st, seed, 7).points);
    const auto c = positions(stroke(s, st, seed, 8).points);
    REQUIRE(a.size() == 51);
    CHECK(a == b);
    REQUIRE(c.size() == 51);
    double apart = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) apart = std::max(apart, glm::length(a[i] - c[i]));
    CHECK(apart > 5.0 * kStep);
    // The truncated random vector turns the heading by a bounded amount a
    // step: at most asin(wander) from the last one (in the tangent plane).
    double turn = 0.0, mean_turn = 0.0;
    for (std::size_t i = 27; i + 1 < a.size(); ++i) {
        // In the tangent plane at a[i], where a great circle goes straight.
        const glm::dvec3 n = glm::normalize(a[i]);
        auto flat = [&](const glm::dvec3& x) { return x - glm::dot(x, n) * n; };
        const double t = angle(flat(a[i] - a[i - 1]), flat(a[i + 1] - a[i]));
        turn = std::max(turn, t);
        mean_turn += t / 23.0;
    }
    CAPTURE(degrees(turn), degrees(mean_turn));
    CHECK(turn < std::asin(st.wander) + 0.1);
    CHECK(mean_turn > 0.1);  // it does wander
}

TEST_CASE("Flocking: separation spreads a flock; cohesion gathers it; alignment aligns it") {
    Scene s(sphere());
    const glm::dvec3 seeds[] = {{0.0, 0.1, 0.9}, {-0.3, 0.2, 0.8}, {0.2, -0.3, 0.8}};
    SECTION("separation") {
        for (const std::size_t n : {std::size_t{6}, std::size_t{25}})
            for (const glm::dvec3& seed : seeds) {
                SteeringSettings st = settings(StrokeDirection::horizontal);
                st.max_steps = 12;
                st.flock.separation = 1.0;
                const FlockRun f = flock(s, st, n, seed);
                REQUIRE(f.paths.size() == n);
                for (const auto& p : f.paths) REQUIRE(p.size() == f.paths[0].size());
                REQUIRE(f.paths[0].size() >= 8);
                const double first = mean_nearest(f.paths, 1), last = mean_nearest(f.paths, f.paths[0].size() - 1);
                CAPTURE(n, seed.x, seed.y, first, last, f.paths[0].size(), agents::to_string(f.outcome.forward));
                CHECK(last > 1.5 * first);
                double off = 0.0;
                for (const auto& p : f.paths)
                    for (const glm::dvec3& x : p) off = std::max(off, s.residual(x));
                CHECK(off <= 1e-6);
            }
    }
    SECTION("cohesion") {
        for (const glm::dvec3& seed : seeds) {
            SteeringSettings st = settings(StrokeDirection::horizontal);
            st.max_steps = 12;
            st.flock_spread = 2.0 * kStep;
            st.flock.cohesion = 1.0;
            const FlockRun f = flock(s, st, 6, seed);
            REQUIRE(f.paths[0].size() >= 8);
            const double first = mean_nearest(f.paths, 1), last = mean_nearest(f.paths, f.paths[0].size() - 1);
            CAPTURE(seed.x, seed.y, first, last, f.paths[0].size(), agents::to_string(f.outcome.forward));
            CHECK(last < 0.5 * first);
        }
    }
    SECTION("alignment") {
        for (const std::uint64_t rng : {1u, 2u, 3u}) {
            SteeringSettings st = settings(StrokeDirection::wander);
            st.max_steps = 12;
            st.wander = 0.3;
            st.flock.alignment = 0.5;
            const FlockRun f = flock(s, st, 6, seeds[0], rng);
            const std::size_t steps = f.paths[0].size();
            REQUIRE(steps >= 8);
            const double first = heading_spread(f.paths, 0), last = heading_spread(f.paths, steps - 2);
            CAPTURE(rng, degrees(first), degrees(last), steps, agents::to_string(f.outcome.forward));
            CHECK(last < 0.5 * first);
        }
    }
}

TEST_CASE("Steering: a path ends at the normal-angle limit, landed there by subdivision") {
    // A great circle of a sphere (the horizontal plane through its centre):
    // each step turns the normal by atan(step / r); the limit lies half-way
    // through a step, so that without subdivision the path would end half a
    // step short of it.
    const double r = 2.0 * kIsoRadius;
    Scene s(sphere(), {0.0, 0.0, 6.0});
    const double per_step = std::atan(kStep / r);
    SteeringSettings st = settings(StrokeDirection::horizontal);
    st.max_normal_angle = 8.5 * per_step;
    const glm::dvec3 seed(0.0, 0.0, r);
    const agents::TraceOutcome out = stroke(s, st, seed);
    CHECK(out.forward == Termination::feature_ended);
    CHECK(out.backward == Termination::feature_ended);
    const glm::dvec3 n0 = glm::normalize(seed);
    const double margin = per_step / std::pow(2.0, st.subdivisions - 1);
    for (const glm::dvec3& end : {out.points.front().position, out.points.back().position}) {
        const double a = angle(n0, end);
        CAPTURE(end.x, end.y, end.z, a, st.max_normal_angle, margin);
        CHECK(a <= st.max_normal_angle + 1e-12);
        CHECK(a >= st.max_normal_angle - margin);
    }
    for (const auto& p : out.points) CHECK(angle(n0, p.position) <= st.max_normal_angle + 1e-12);
    CHECK(out.points.size() == 2 * 9 + 1);  // 8 full steps and the landed one, each way
}

TEST_CASE("Steering: a path ends where strokes are dense already") {
    Scene s(sphere(), {0.0, 0.0, 6.0});
    const double r = 2.0 * kIsoRadius;
    // A patch of stroke points round the point 30° along the great circle
    // the path follows (+x from the front).
    agents::StrokeDensity density(kStep);
    const double a0 = 30.0 * std::numbers::pi / 180.0;
    for (int i = -4; i <= 4; ++i)
        for (int j = -4; j <= 4; ++j) {
            const double a = a0 + 0.25 * kStep * i / r, b = 0.25 * kStep * j / r;
            density.add(r * glm::dvec3(std::sin(a) * std::cos(b), std::sin(b), std::cos(a) * std::cos(b)));
        }
    SteeringSettings st = settings(StrokeDirection::horizontal);
    st.max_normal_angle = 0.0;
    st.density = &density;
    st.density_radius = kStep;
    st.density_limit = 3;
    const agents::TraceOutcome out = stroke(s, st, {0.0, 0.0, r});
    CAPTURE(out.points.size(), agents::to_string(out.forward), agents::to_string(out.backward));
    CHECK(out.forward == Termination::hit_traced);   // towards +x, into the patch
    CHECK(out.backward == Termination::max_steps);  // the other way is clear
    for (const auto& p : out.points) CHECK(density.count_near(p.position, kStep) < 3);
    // It stopped at the patch: the next eighth of a step is dense.
    const glm::dvec3 last = out.points.back().position, before = out.points[out.points.size() - 2].position;
    const glm::dvec3 further = agents::correct_to_surface(*s.ev, last + 0.125 * kStep * glm::normalize(last - before), 12).position;
    CHECK(density.count_near(further, kStep) >= 3);
    // A start in the patch has nothing to stroke.
    CHECK(stroke(s, st, r * glm::dvec3(std::sin(a0), 0.0, std::cos(a0))).points.empty());
}

TEST_CASE("Steering: a path ends where the curvature changes sign") {
    // Two blended spheres with a concave neck (K < 0) between them; a
    // horizontal path along y = 0 from the right one's front towards it.
    test::TreeBuilder b;
    b.op(field::NodeKind::blend, {b.point({-0.55, 0, 0}, 1.0), b.point({0.55, 0, 0}, 1.0)});
    Scene s(b.model(), {0.0, 0.0, 6.0});
    for (const double x : {0.45, 0.6, 0.7}) {
        SteeringSettings st = settings(StrokeDirection::horizontal);
        st.max_normal_angle = 0.0;
        st.stop_at_curvature_sign = true;
        st.max_steps = 20;
        const agents::TraceOutcome out = stroke(s, st, {x, 0.0, 0.6});
        CAPTURE(x, out.points.size(), agents::to_string(out.forward), agents::to_string(out.backward));
        CHECK(out.backward == Termination::feature_ended);  // −x, into the neck
        for (const auto& p : out.points) {
            const field::Curvature k = s.ev->curvature(p.position);
            CHECK(k.gaussian > 0.0);
            CHECK(k.mean > 0.0);
        }
        // The first point is the end of the backward way: an eighth of a step
        // further on, the surface is a saddle.
        const glm::dvec3 end = out.points.front().position, next = out.points[1].position;
        CHECK(end.x < next.x);
        const glm::dvec3 further = agents::correct_to_surface(*s.ev, end + 0.125 * kStep * glm::normalize(end - next), 12).position;
        CHECK(s.ev->curvature(further).gaussian < 0.0);
    }
}

TEST_CASE("centroid_stroke: shorter where the surface is more curved, on the surface, along the direction") {
    SECTION("two spheres") {
        test::TreeBuilder b;
        b.op(field::NodeKind::union_, {b.point({-2.0, 0, 0}, 1.0), b.point({2.0, 0, 0}, 3.0)});
        Scene s(b.model());
        const double length = 0.3;
        std::vector<double> lengths;
        for (const auto& [centre, r] : {std::pair{glm::dvec3(-2.0, 0.0, 0.0), kIsoRadius},
                                        std::pair{glm::dvec3(2.0, 0.0, 0.0), 3.0 * kIsoRadius}}) {
            const glm::dvec3 at = centre + glm::dvec3(0.0, 0.3, 1.05 * r);
            const auto pts = agents::centroid_stroke(*s.ev, at, StrokeDirection::principal1, length, 7);
            REQUIRE(pts.size() == 7);
            double arc = 0.0;
            for (std::size_t i = 0; i < pts.size(); ++i) {
                CHECK(s.residual(pts[i].position) <= 1e-6);
                if (i > 0) arc += glm::length(pts[i].position - pts[i - 1].position);
            }
            // The polyline's length l / (1 + l/r), points equally spaced.
            CAPTURE(r, arc);
            CHECK(arc == Approx(length / (1.0 + length / r)).epsilon(1e-3));
            for (std::size_t i = 2; i < pts.size(); ++i)
                CHECK(glm::length(pts[i].position - pts[i - 1].position) ==
                      Approx(glm::length(pts[1].position - pts[0].position)).epsilon(1e-3));
            // The middle point is the centre projected onto the surface.
            CHECK(glm::length(pts[3].position - agents::correct_to_surface(*s.ev, at, 12).position) < 1e-12);
            lengths.push_back(arc);
        }
        CHECK(lengths[0] < 0.8 * lengths[1]);
    }
    SECTION("a torus") {
        Scene s(torus());
        for (const auto& [phi, v] : {std::pair{0.3, 0.5}, std::pair{2.0, 2.4}, std::pair{4.0, -1.0}})
            for (const StrokeDirection d : {StrokeDirection::principal1, StrokeDirection::principal2})
                for (const int n : {2, 6}) {
                    const auto pts = agents::centroid_stroke(*s.ev, on_torus(phi, v), d, 0.2, n);
                    REQUIRE(pts.size() == static_cast<std::size_t>(n));
                    double worst = 0.0;
                    for (std::size_t i = 1; i < pts.size(); ++i) {
                        const glm::dvec3 m = 0.5 * (pts[i].position + pts[i - 1].position);
                        const glm::dvec3 e = d == StrokeDirection::principal1 ? around_tube(m) : around_ring(m);
                        worst = std::max(worst, std::acos(std::min(1.0, std::abs(glm::dot(
                                                    glm::normalize(pts[i].position - pts[i - 1].position), e)))));
                    }
                    for (const auto& p : pts) CHECK(s.residual(p.position) <= 1e-6);
                    CAPTURE(phi, v, blackboard::to_string(d), n, degrees(worst));
                    CHECK(degrees(worst) < 5.0);
                }
    }
    SECTION("bad arguments") {
        Scene s(sphere());
        CHECK_THROWS_WITH(agents::centroid_stroke(*s.ev, {0, 0, 1}, StrokeDirection::wander, 0.2, 5),
                          "centroid stroke: expected the direction principal1 or principal2, got wander");
        CHECK_THROWS_WITH(agents::centroid_stroke(*s.ev, {0, 0, 1}, StrokeDirection::principal1, 0.0, 5),
                          Catch::StartsWith("centroid stroke: the length must be a positive number"));
        CHECK_THROWS_WITH(agents::centroid_stroke(*s.ev, {0, 0, 1}, StrokeDirection::principal1, 0.2, 1),
                          "centroid stroke: needs at least 2 points, got 1");
        CHECK(agents::centroid_stroke(*s.ev, {0, 0, 30}, StrokeDirection::principal1, 0.2, 5).empty());  // no surface there
    }
}

TEST_CASE("normal_curvature: Euler's formula between the principal curvatures") {
    Scene s(torus());
    const glm::dvec3 p = agents::correct_to_surface(*s.ev, on_torus(0.7, 0.9), 12).position;
    const field::Curvature k = s.ev->curvature(p);
    const double v = 0.9;
    CHECK(agents::normal_curvature(k, around_tube(p)) == Approx(1.0 / kTube).epsilon(1e-6));
    CHECK(agents::normal_curvature(k, around_ring(p)) == Approx(std::cos(v) / (kRing + kTube * std::cos(v))).epsilon(1e-6));
    const double t = 0.4;
    CHECK(agents::normal_curvature(k, std::cos(t) * around_tube(p) + std::sin(t) * around_ring(p)) ==
          Approx(k.k1 * std::cos(t) * std::cos(t) + k.k2 * std::sin(t) * std::sin(t)));
}

TEST_CASE("between_pairs: points at equal arc-length fractions of two paths") {
    const std::vector<glm::dvec3> a = {{0, 0, 0}, {1, 0, 0}, {3, 0, 0}};  // length 3, uneven points
    const std::vector<glm::dvec3> b = {{0, 1, 0}, {0, 2, 0}};             // length 1
    const auto pairs = agents::between_pairs(a, b, 4);
    REQUIRE(pairs.size() == 4);
    for (std::size_t i = 0; i < 4; ++i) {
        CAPTURE(i);
        CHECK(glm::length(pairs[i].first - glm::dvec3(static_cast<double>(i), 0, 0)) < 1e-12);
        CHECK(glm::length(pairs[i].second - glm::dvec3(0, 1.0 + i / 3.0, 0)) < 1e-12);
    }
    const auto one = agents::between_pairs(a, b, 1);
    REQUIRE(one.size() == 1);
    CHECK(glm::length(one[0].first - glm::dvec3(1.5, 0, 0)) < 1e-12);
    CHECK(agents::between_pairs(a, {}, 3).empty());
    CHECK(agents::between_pairs(a, b, 0).empty());
}

TEST_CASE("StrokeDensity::count_near counts the points within a radius") {
    agents::StrokeDensity d(0.1);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<glm::dvec3> pts;
    for (int i = 0; i < 2000; ++i) {
        pts.push_back({u(rng), u(rng), u(rng)});
        d.add(pts.back());
    }
    CHECK(d.size() == 2000);
    for (const double radius : {0.0, 0.05, 0.1, 0.37, 5.0})
        for (const glm::dvec3& p : {glm::dvec3(0.0), glm::dvec3(0.5, -0.2, 0.9), pts[17]}) {
            std::size_t brute = 0;
            for (const glm::dvec3& q : pts) brute += glm::length(q - p) <= radius;
            CAPTURE(radius, p.x);
            CHECK(d.count_near(p, radius) == brute);
        }
    CHECK_THROWS_WITH(agents::StrokeDensity(0.0), Catch::StartsWith("stroke density: the cell must be a positive number"));
}

TEST_CASE("stroke and flock are registered behaviours") {
    const agents::BehaviourRegistry& builtin = agents::builtin_behaviours();
    const agents::BehaviourInfo& st = builtin.at("stroke");
    const agents::BehaviourInfo& fl = builtin.at("flock");
    for (const agents::BehaviourInfo* info : {&st, &fl}) {
        CAPTURE(info->name);
        CHECK(info->kind == blackboard::FeatureKind::user);
        CHECK_FALSE(info->keeps_line);
        CHECK(info->rank == 20);
        CHECK_FALSE(info->samples_curvature);
    }
    CHECK(st.team_size == 1);
    CHECK(fl.team_size == 6);
    CHECK(builtin.tracer_for(blackboard::FeatureKind::user) == nullptr);

    Scene s(torus());
    const agents::TraceSettings ts = trace_settings();
    const glm::dvec3 seed = on_torus(0.5, 0.5);
    SECTION("without steering settings: the defaults, principal1 with the trace step") {
        const agents::BehaviourContext c{s.model.camera, ts, 3};
        agents::Smarticle sm(1, *s.board, s.traced, *s.ev);
        agents::Team team({&sm});
        const auto out = agents::run_team(team, *st.make(c), seed);
        SteeringSettings expected = settings(StrokeDirection::principal1);
        CHECK(positions(out.points) == positions(stroke(s, expected, seed, 3).points));
        CHECK(out.points.size() > 10);
    }
    SECTION("with steering settings, and a flock of 25 registered by an embedder") {
        SteeringSettings ss = settings(StrokeDirection::horizontal);
        ss.max_steps = 7;
        ss.flock.separation = 1.0;
        const agents::BehaviourContext c{s.model.camera, ts, 3, &ss};
        agents::BehaviourRegistry r;
        agents::register_builtin_behaviours(r);
        r.add({"flock25", 25, blackboard::FeatureKind::user, false, 20, false, fl.make});
        const agents::BehaviourInfo& info = r.at("flock25");
        std::vector<std::unique_ptr<agents::Smarticle>> members;
        std::vector<agents::Smarticle*> raw;
        for (std::size_t i = 0; i < info.team_size; ++i) {
            members.push_back(std::make_unique<agents::Smarticle>(i + 1, *s.board, s.traced, *s.ev));
            raw.push_back(members.back().get());
        }
        agents::Team team(raw);
        const auto behaviour = info.make(c);
        CHECK_FALSE(behaviour->both_ways());
        const auto out = agents::run_team(team, *behaviour, seed);
        const FlockRun direct = flock(s, ss, 25, seed, 3);
        for (std::size_t i = 0; i < 25; ++i) {
            CAPTURE(i);
            REQUIRE(members[i]->history().size() == 8);
            for (std::size_t k = 0; k < 8; ++k) CHECK(members[i]->history()[k].position == direct.paths[i][k]);
        }
        CHECK(out.points.size() == 8);  // the leader's path
        ss.direction = StrokeDirection::centroid;
        CHECK_THROWS_WITH(st.make(c), Catch::Contains("centroid strokes are made at a point"));
    }
}

TEST_CASE("Steering: at umbilics a principal stroke keeps its heading") {
    // Every point of a sphere is an umbilic: the stroke goes straight on,
    // along a great circle (one plane through the centre).
    Scene s(sphere());
    for (const StrokeDirection d : {StrokeDirection::principal1, StrokeDirection::principal2})
        for (const glm::dvec3& seed : {glm::dvec3(0.1, 0.2, 0.9), glm::dvec3(-0.5, 0.6, 0.3)}) {
            SteeringSettings st = settings(d);
            st.max_normal_angle = 0.0;
            const auto pts = positions(stroke(s, st, seed).points);
            REQUIRE(pts.size() == 61);
            const glm::dvec3 n = glm::normalize(glm::cross(pts[0], pts[60]));
            double worst = 0.0;
            for (const glm::dvec3& p : pts) worst = std::max(worst, std::abs(glm::dot(n, p)));
            CAPTURE(blackboard::to_string(d), worst);
            CHECK(worst < 1e-6);
            CHECK(glm::length(pts[60] - pts[0]) > 20.0 * kStep);  // it went somewhere
        }
}

TEST_CASE("Steering: contour strokes run perpendicular to the view") {
    Scene s(sphere());
    const field::Camera& cam = s.model.camera;
    // Away from the point that faces the eye, where n × V vanishes.
    for (const glm::dvec3& seed : {glm::dvec3(0.6, 0.1, 0.5), glm::dvec3(-0.5, 0.6, 0.3), glm::dvec3(0.7, -0.1, 0.2)}) {
        SteeringSettings st = settings(StrokeDirection::contour);
        st.max_normal_angle = 0.0;
        const auto pts = positions(stroke(s, st, seed).points);
        REQUIRE(pts.size() == 61);
        double worst = 0.0;
        for (std::size_t i = 1; i < pts.size(); ++i) {
            const glm::dvec3 m = glm::normalize(0.5 * (pts[i] + pts[i - 1]));  // the sphere's normal there
            const glm::dvec3 e = glm::normalize(glm::cross(m, cam.view_vector(m * 2.0 * kIsoRadius)));
            worst = std::max(worst, std::acos(std::min(1.0, std::abs(glm::dot(glm::normalize(pts[i] - pts[i - 1]), e)))));
        }
        CAPTURE(seed.x, seed.y, degrees(worst));
        CHECK(degrees(worst) < 5.0);
    }
}

TEST_CASE("Steering: a path ends at a crease, landed there by subdivision") {
    // Two spheres in a union meet on a circle in the plane x = 0.15; a
    // horizontal path along y = 0 from the left one crosses it.
    const std::vector<test::Sphere> spheres = {{{-0.2, 0.0, 0.0}, kIsoRadius}, {{0.5, 0.0, 0.0}, kIsoRadius}};
    test::TreeBuilder b;
    b.op(field::NodeKind::union_, {b.point(spheres[0].c, 1.0), b.point(spheres[1].c, 1.0)});
    Scene s(b.model(), {0.0, 0.0, 6.0});
    const std::vector<glm::dvec3> crease = test::union_creases(spheres, 3600);
    for (const double x : {-0.3, -0.2, -0.1}) {
        SteeringSettings st = settings(StrokeDirection::horizontal);
        st.max_normal_angle = 0.0;
        const agents::TraceOutcome out = stroke(s, st, {x, 0.0, 0.5});
        CAPTURE(x, out.points.size(), agents::to_string(out.forward), agents::to_string(out.backward));
        CHECK(out.forward == Termination::hit_crease);
        // Every point on the start's sphere; the last within a sixteenth of
        // a step of the crease.
        for (const auto& p : out.points) CHECK(glm::length(p.position - spheres[0].c) == Approx(kIsoRadius));
        const double gap = test::nearest(crease, out.points.back().position);
        CAPTURE(gap);
        CHECK(gap < kStep / 8.0);
    }
}
