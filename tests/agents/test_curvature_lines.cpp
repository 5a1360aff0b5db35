// Curvature lines only where the mean curvature really changes sign
// (hysteresis, agents/contour_tracer.cpp): a seed on a slab's flat face,
// where H is zero up to rounding, starts no line; on a fat torus the tracer
// follows an H = 0 circle all the way round.

#include "agents/contour_tracer.hpp"
#include "tests/util/trace_settings.hpp"
#include "tests/util/tree_builder.hpp"

#include <catch2/catch.hpp>

#include <cmath>

using namespace smarticles;

namespace {

agents::TraceSettings settings(const field::Field& f, const blackboard::Blackboard& board, double flat) {
    agents::TraceSettings ts = test::trace_settings(f, board);
    ts.precision = 1e-7 * f.bounds().diagonal();
    ts.zero_tolerance = 1e-7;
    ts.flat_curvature = flat / f.bounds().diagonal();
    ts.criteria.traced_radius = 0.0;
    return ts;
}

agents::TraceOutcome trace_from(const field::Model& m, const field::Field& f, double flat, const glm::dvec3& seed) {
    field::Evaluator ev(f, field::Restriction::full);
    blackboard::Blackboard board(f.bounds(), {64, 20});
    agents::TracedIndex traced(1.0);
    const agents::TraceSettings ts = settings(f, board, flat);
    const agents::ContourTracer tracer(agents::ZeroSet::mean_curvature, m.camera, ts);
    agents::Smarticle sm(1, board, traced, ev);
    sm.criteria = ts.criteria;
    sm.kind = blackboard::FeatureKind::curvature;
    return tracer.trace(sm, seed);
}

}  // namespace

TEST_CASE("a curvature line does not start on a flat face") {
    test::TreeBuilder b;
    b.rect({0, 0, 0}, {1.5, 0, 0}, {0, 1.0, 0}, 0.6);  // faces at z = ±0.27
    field::Model m = b.model();
    m.camera.eye = {1, 2, 6};
    const field::Field f(m);
    const double face = std::sqrt(1.0 - std::cbrt(0.5)) * 0.6;
    for (const glm::dvec3 seed : {glm::dvec3(0.2, 0.1, face), glm::dvec3(-0.7, 0.4, face), glm::dvec3(1.0, -0.6, -face)}) {
        CAPTURE(seed.x, seed.y, seed.z);
        // With the hysteresis: H is zero on the face, not changing sign.
        CHECK(trace_from(m, f, 0.25, seed).points.size() < 2);
        // Without it (no flat curvature) the tracer follows the noise of H
        // across the face.
        CHECK(trace_from(m, f, 0.0, seed).points.size() >= 2);
    }
}

TEST_CASE("a curvature line follows a real sign change of H all the way round") {
    const double ring = 1.0, radius = 1.6, r = std::sqrt(1.0 - std::cbrt(0.5)) * radius;
    test::TreeBuilder b;
    b.circle({0, 0, 0}, {0, 0, 1}, ring, radius);
    field::Model m = b.model();
    m.camera.eye = {0.5, 4, 6};
    const field::Field f(m);
    const double cv = -ring / (2.0 * r), rho = ring + r * cv, h = r * std::sqrt(1.0 - cv * cv);
    for (const double phi : {0.3, 2.0, 4.5}) {
        CAPTURE(phi);
        const agents::TraceOutcome o = trace_from(m, f, 0.25, {rho * std::cos(phi) + 0.01, rho * std::sin(phi), h - 0.01});
        CHECK(o.closed);
        REQUIRE(o.points.size() > 10);
        double worst = 0.0;
        for (const agents::SurfacePoint& p : o.points)
            worst = std::max(worst, std::hypot(std::hypot(p.position.x, p.position.y) - rho, p.position.z - h));
        CHECK(worst < 1e-4);
    }
}
