// Steering and flocking (§5.4, §5.5): strokes along flow fields, planes,
// wander and seek paths on spheres and tori, against closed-form geometry;
// the constrained behaviour's ends at a region's boundary; the flocking
// forces' effect on a flock; centroid strokes and the pairs between paths.

#include "agents/flocking.hpp"
#include "agents/steering.hpp"
#include "tests/util/tree_builder.hpp"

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

struct Scene {
    field::Model model;
    std::unique_ptr<field::Field> field;
    std::unique_ptr<field::Evaluator> ev;
    std::unique_ptr<blackboard::Blackboard> board;
    agents::TracedIndex traced{1.0};
    explicit Scene(field::Model m, glm::dvec3 eye = {0.3, 0.4, 5.0}) : model(std::move(m)) {
        model.camera.eye = eye;
        model.camera.target = {0, 0, 0};
        field = std::make_unique<field::Field>(model);
        ev = std::make_unique<field::Evaluator>(*field, field::Restriction::full);
        board = std::make_unique<blackboard::Blackboard>(field->bounds(), blackboard::BlackboardOptions{64, 10});
    }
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
                                          StrokeDirection::wander,     StrokeDirection::seek};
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
            st.max_steps = d == StrokeDirection::seek ? 200 : 30;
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
