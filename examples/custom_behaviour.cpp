// A behaviour of the embedder's own, registered by name and run through the
// engine: path following on a plane (§5.4.3). A smarticle walks the surface
// along the plane's intersection with it — its direction ∇f × N, every step
// corrected back onto the surface and into the plane — until it is back at
// its start. On a sphere and a plane through it the path is a circle of
// known radius; the program checks that and exits non-zero when it fails.

#include "agents/behaviour.hpp"
#include "engine/manager.hpp"
#include "field/field.hpp"
#include "field/loader.hpp"

#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>

using namespace smarticles;

namespace {

class PlanePath final : public agents::Behaviour {
public:
    PlanePath(const glm::dvec3& normal, double step) : n_(glm::normalize(normal)), step_(step) {}

    std::optional<agents::SurfacePoint> begin(agents::Team& team, const glm::dvec3& seed) override {
        offset_ = glm::dot(seed, n_);  // the plane through the seed
        const auto p = onto_plane_and_surface(team.evaluator(), seed);
        if (!p) return std::nullopt;
        team[0].start(*p);
        start_ = p_ = *p;
        dir_ = glm::dvec3(0.0);
        return p;
    }
    void turn(agents::Team& team) override {
        team[0].jump(start_);
        p_ = start_;
        dir_ = -first_dir_;
    }
    agents::Proposal propose(agents::Team& team, std::size_t) override {
        glm::dvec3 d = agents::unit_or_zero(glm::cross(p_.gradient, n_));  // eq 5.8: along the plane's contour
        if (glm::dot(dir_, dir_) > 0.0 ? glm::dot(d, dir_) < 0.0 : false) d = -d;
        if (glm::dot(first_dir_, first_dir_) == 0.0) first_dir_ = d;
        agents::Proposal prop;
        const auto q = onto_plane_and_surface(team.evaluator(), p_.position + step_ * d);
        prop.converged = q.has_value() && glm::dot(d, d) > 0.0;
        if (q) prop.point = prop.line_point = *q;
        d_ = d;
        return prop;
    }
    void moved(agents::Team&, std::span<const agents::Proposal> props) override {
        dir_ = d_;
        p_ = props[0].point;
    }

private:
    // Alternating projections: into the plane, then a Newton step onto the
    // surface, until both hold.
    std::optional<agents::SurfacePoint> onto_plane_and_surface(field::Evaluator& ev, glm::dvec3 x) const {
        for (int it = 0; it < 30; ++it) {
            x -= (glm::dot(x, n_) - offset_) * n_;
            const agents::SurfacePoint s = agents::correct_to_surface(ev, x, 1);
            x = s.position;
            if (std::abs(glm::dot(x, n_) - offset_) < 1e-12 && std::abs(s.value - ev.field().iso()) < 1e-12) return s;
        }
        return std::nullopt;
    }

    glm::dvec3 n_;
    double step_;
    double offset_ = 0.0;
    agents::SurfacePoint start_, p_;
    glm::dvec3 dir_{0.0}, d_{0.0}, first_dir_{0.0};
};

}  // namespace

int main() {
    // One sphere of field radius 2: its surface (iso 0.5) has radius
    // 2 · sqrt(1 − cbrt(1/2)).
    const char* json = R"({
      "name": "sphere",
      "root": {"prim": "point", "center": [0, 0, 0], "radius": 2.0}
    })";
    const field::LoadResult loaded = field::parse_model(json);
    const field::Field field(loaded.model);

    agents::BehaviourRegistry behaviours;
    agents::register_builtin_behaviours(behaviours);
    // A team of one, kept as a user line, after the built-in tasks, no
    // curvature in its samples.
    behaviours.add({"plane_path", 1, blackboard::FeatureKind::user, true, 5, false, [](const agents::BehaviourContext& c) {
                        return std::make_unique<PlanePath>(glm::dvec3(0, 0, 1), c.settings.step);
                    }});

    engine::EngineOptions options;
    options.behaviours = &behaviours;
    options.automatic = false;  // only the tasks asked for
    const double z0 = 0.4;
    options.tasks = {{"plane_path", {1.0, 0.0, z0}}};
    engine::RunResult result;
    tbb::task_arena arena(2);
    arena.execute([&] { result = engine::run(loaded.model, field, options); });

    const double r = 2.0 * std::sqrt(1.0 - std::cbrt(0.5));
    const double expected = std::sqrt(r * r - z0 * z0);
    field::Evaluator ev(field);
    int paths = 0;
    bool ok = true;
    for (const auto& l : result.lines) {
        if (l.line.kind != blackboard::FeatureKind::user) continue;
        ++paths;
        double worst_plane = 0.0, worst_f = 0.0, worst_radius = 0.0;
        for (const glm::dvec3& p : l.line.points) {
            worst_plane = std::max(worst_plane, std::abs(p.z - z0));
            worst_f = std::max(worst_f, std::abs(ev.value(p) - field.iso()));
            worst_radius = std::max(worst_radius, std::abs(std::hypot(p.x, p.y) - expected));
        }
        std::printf("plane_path: %zu points, %s, |z - z0| <= %.1e, |f - iso| <= %.1e, radius within %.1e of %.6f\n",
                    l.line.points.size(), l.line.closed ? "closed" : "open", worst_plane, worst_f, worst_radius, expected);
        ok = ok && l.line.closed && l.line.points.size() >= 20 && worst_plane < 1e-9 && worst_f < 1e-9 &&
             worst_radius < 1e-6;
    }
    std::printf("plane_path: %d path(s), %llu field evaluations\n", paths,
                static_cast<unsigned long long>(result.stats.field_evals));
    if (paths != 1 || !ok) {
        std::fprintf(stderr, "custom_behaviour: the plane path is not the expected circle\n");
        return 1;
    }
    return 0;
}
