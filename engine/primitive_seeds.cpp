#include "engine/primitive_seeds.hpp"

#include "agents/surface_probe.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace smarticles::engine {

std::optional<glm::dvec3> first_crossing(field::Evaluator& ev, const field::Tape* tape, const glm::dvec3& x,
                                         const glm::dvec3& u, double reach, bool inside, int steps) {
    const double iso = ev.field().iso();
    auto is_inside = [&](const glm::dvec3& p) { return (tape ? ev.sample(*tape, p).value : ev.value(p)) >= iso; };
    double lo = 0.0, hi = -1.0;
    for (int k = 1; k <= 4; ++k) {
        const double t = 0.25 * reach * k;
        if (is_inside(x + t * u) != inside) {
            hi = t;
            break;
        }
        lo = t;
    }
    if (hi < 0.0) return std::nullopt;
    for (int k = 0; k < steps; ++k) {
        const double mid = 0.5 * (lo + hi);
        if (is_inside(x + mid * u) == inside) lo = mid;
        else hi = mid;
    }
    return x + (0.5 * (lo + hi)) * u;
}

PrimitiveSeeds primitive_seeds(const field::Field& field, const field::Camera& camera,
                               const std::function<field::Evaluator&()>& evaluator, const PrimitiveSeedRules& rules) {
    const std::size_t n = field.primitive_count();
    std::vector<std::vector<glm::dvec3>> found(n);
    std::vector<char> small(n, 0);
    std::vector<double> scale(n, 0.0);
    tbb::parallel_for(std::size_t{0}, n, [&](std::size_t i) {
        const field::Box& support = field.primitive_support(static_cast<std::uint32_t>(i));
        const glm::dvec3 extent = support.hi - support.lo;
        const double width = std::min({extent.x, extent.y, extent.z});
        if (!(width > 0.0) || width >= rules.small * rules.voxel) return;
        small[i] = 1;
        scale[i] = std::max(0.05 * width, rules.min_scale);
        field::Evaluator& ev = evaluator();
        const double reach = width;  // twice the radius of influence, at least: the surface lies within
        for (const field::Field::SkeletonSample& s :
             field.skeleton_samples(static_cast<std::uint32_t>(i), rules.spacing * rules.voxel, rules.per_primitive)) {
            const glm::dvec3 v = camera.view_vector(s.position);
            // Across the viewing direction: beside a tube (perpendicular to
            // its skeleton too), or all round a ball or a slab's centre.
            glm::dvec3 a = glm::cross(v, s.tangent);
            std::vector<glm::dvec3> dirs;
            if (glm::dot(a, a) > 1e-4) {
                a = glm::normalize(a);
                dirs = {a, -a};
            } else {
                glm::dvec3 b;
                agents::tangent_basis(v, a, b);
                dirs = {a, -a, b, -b};
            }
            const bool inside = ev.value(s.position) >= ev.field().iso();
            for (const glm::dvec3& u : dirs)
                if (auto q = first_crossing(ev, nullptr, s.position, u, reach, inside, rules.bisection_steps))
                    found[i].push_back(*q);
        }
    });
    PrimitiveSeeds out;
    for (std::size_t i = 0; i < n; ++i) {
        out.primitives += small[i];
        for (const glm::dvec3& p : found[i]) {
            if (out.points.size() >= rules.max_seeds) return out;
            out.points.push_back(p);
            out.scales.push_back(scale[i]);
        }
    }
    return out;
}

}  // namespace smarticles::engine
