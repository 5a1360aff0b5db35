// A behaviour of the embedder's own, registered by name and run by the
// engine through the public API: path following on a plane. A smarticle
// walks the surface along the plane's intersection with it — its direction
// ∇f × n, every step projected back onto the surface and into the plane —
// until it is back at its start. On a sphere and a plane through it the
// path is a circle of known radius; the program checks that and exits
// non-zero when it fails.
//
//   example_custom_behaviour

#include <smarticles/smarticles.hpp>

#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>

namespace {

using smarticles::Vec3;

Vec3 operator+(const Vec3& a, const Vec3& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
Vec3 operator-(const Vec3& a, const Vec3& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
Vec3 operator*(double s, const Vec3& a) { return {s * a.x, s * a.y, s * a.z}; }
Vec3 operator-(const Vec3& a) { return {-a.x, -a.y, -a.z}; }
double dot(const Vec3& a, const Vec3& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
Vec3 cross(const Vec3& a, const Vec3& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }
Vec3 unit_or_zero(const Vec3& v) {
    const double l = std::sqrt(dot(v, v));
    return l > 1e-300 ? (1.0 / l) * v : Vec3{};
}

// One smarticle on the plane n·x = n·seed. Its state is the last point and
// the direction it came along, so that it keeps going the same way.
class PlanePath final : public smarticles::Behaviour {
public:
    PlanePath(const Vec3& normal, double step) : n_(unit_or_zero(normal)), step_(step) {}

    std::optional<smarticles::SurfaceSample> begin(smarticles::Team& team, const Vec3& seed) override {
        offset_ = dot(seed, n_);  // the plane through the seed
        const auto p = onto_plane_and_surface(team.field(), seed);
        if (!p) return std::nullopt;  // the plane misses the surface here
        start_ = p_ = *p;             // the one member starts at the line's first point
        return p;
    }
    void turn(smarticles::Team&) override {
        // Only reached when the path did not close: the other way from the start.
        p_ = start_;
        dir_ = -first_dir_;
    }
    smarticles::Proposal propose(smarticles::Team& team, std::size_t) override {
        Vec3 d = unit_or_zero(cross(p_.gradient, n_));  // along the plane's contour on the surface
        if (dot(dir_, dir_) > 0.0 && dot(d, dir_) < 0.0) d = -d;
        if (dot(first_dir_, first_dir_) == 0.0) first_dir_ = d;
        smarticles::Proposal prop;
        const auto q = onto_plane_and_surface(team.field(), p_.position + step_ * d);
        prop.converged = q.has_value() && dot(d, d) > 0.0;
        if (q) prop.point = *q;
        d_ = d;
        return prop;
    }
    void moved(smarticles::Team&, std::span<const smarticles::Proposal> props) override {
        dir_ = d_;
        p_ = props[0].point;
    }

private:
    // Alternating projections: into the plane, then a Newton step onto the
    // surface, until both hold.
    std::optional<smarticles::SurfaceSample> onto_plane_and_surface(smarticles::FieldProbe& field, Vec3 x) const {
        for (int it = 0; it < 30; ++it) {
            x = x - (dot(x, n_) - offset_) * n_;
            const smarticles::SurfaceSample s = field.project(x, 1);
            x = s.position;
            if (std::abs(dot(x, n_) - offset_) < 1e-12 && std::abs(s.value - field.iso()) < 1e-12) return s;
        }
        return std::nullopt;
    }

    Vec3 n_;
    double step_;
    double offset_ = 0.0;
    smarticles::SurfaceSample start_, p_;
    Vec3 dir_{}, d_{}, first_dir_{};
};

}  // namespace

int main() {
    try {
        // One sphere of field radius 2: its surface (iso 0.5) has radius
        // 2 · sqrt(1 − cbrt(1/2)).
        const smarticles::Model model = smarticles::Model::parse(R"({
          "name": "sphere",
          "root": {"prim": "point", "center": [0, 0, 0], "radius": 2.0}
        })");

        smarticles::Behaviours behaviours;  // the built-in ones, and the plane path:
        smarticles::BehaviourInfo plane;
        plane.name = "plane_path";
        plane.team_size = 1;
        plane.kind = smarticles::LineKind::user;  // its paths are kept as user lines
        plane.rank = 5;                           // after the built-in tasks
        plane.samples_curvature = false;          // it needs no curvature on its way
        plane.make = [](const smarticles::BehaviourContext& c) {
            return std::make_unique<PlanePath>(Vec3{0, 0, 1}, c.step);
        };
        behaviours.add(std::move(plane));

        const double z0 = 0.4;
        smarticles::RunOptions options;
        options.behaviours = &behaviours;
        options.automatic = false;  // only the tasks asked for
        options.tasks = {{"plane_path", {1.0, 0.0, z0}}};
        tbb::task_arena arena(2);
        options.arena = &arena;
        const smarticles::Result result = model.run(options);

        const double r = 2.0 * std::sqrt(1.0 - std::cbrt(0.5));
        const double expected = std::sqrt(r * r - z0 * z0);
        int paths = 0;
        bool ok = true;
        for (const smarticles::Line& l : result.lines) {
            if (l.kind != smarticles::LineKind::user) continue;
            ++paths;
            double worst_plane = 0.0, worst_f = 0.0, worst_radius = 0.0;
            for (const smarticles::LinePoint& pt : l.points) {
                const Vec3& p = pt.position;
                worst_plane = std::max(worst_plane, std::abs(p.z - z0));
                worst_f = std::max(worst_f, std::abs(model.sample(p).value - model.iso()));
                worst_radius = std::max(worst_radius, std::abs(std::hypot(p.x, p.y) - expected));
            }
            std::printf("plane_path: %zu points, %s, |z - z0| <= %.1e, |f - iso| <= %.1e, radius within %.1e of %.6f\n",
                        l.points.size(), l.closed ? "closed" : "open", worst_plane, worst_f, worst_radius, expected);
            ok = ok && l.closed && l.points.size() >= 20 && worst_plane < 1e-9 && worst_f < 1e-9 &&
                 worst_radius < 1e-6;
        }
        std::printf("plane_path: %d path(s), %llu field evaluations\n", paths,
                    static_cast<unsigned long long>(result.stats.field_evals));
        if (paths != 1 || !ok) {
            std::fprintf(stderr, "custom_behaviour: the plane path is not the expected circle\n");
            return 1;
        }
        return 0;
    } catch (const smarticles::Error& e) {
        std::fprintf(stderr, "custom_behaviour: %s\n", e.what());
        return 2;
    }
}
