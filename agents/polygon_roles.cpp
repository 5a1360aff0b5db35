// The built-in polygon-processing roles (§5.3), one per kind of feature:
//   silhouette finder  edges where n·V changes sign (eqs 5.1–5.3, V eq 2.17)
//   curvature finder   edges where the mean curvature changes sign (eq 5.4)
//   crease finder      edges whose end points' gradients differ by more
//                      than a threshold angle (§5.3.3); the crossing is
//                      found by bisection on the surface between them
// Silhouette and curvature crossings on an edge that crosses a crease are
// the crease's (§5.3.2).

#include "agents/behaviour.hpp"
#include "agents/surface_probe.hpp"

namespace smarticles::agents {

namespace {

using blackboard::SamplePoint;

class EdgeRole : public PolygonRole {
public:
    explicit EdgeRole(const PolygonRoleContext& c) : c_(c) {}

protected:
    std::optional<glm::dvec3> discontinuity(field::Evaluator& ev, const SamplePoint& p, const SamplePoint& q) const {
        return c_.discontinuity(ev, p, q);
    }
    bool wide(const SamplePoint& p, const SamplePoint& q) const { return c_.wide(p, q); }
    // The zero of a scalar with values s0 at p and s1 at q, unless the edge
    // crosses a crease (then the crossing is the crease's).
    std::optional<glm::dvec3> zero(field::Evaluator& ev, const SamplePoint& p, const SamplePoint& q, double s0,
                                   double s1) const {
        if (!((s0 < 0.0 && s1 >= 0.0) || (s0 >= 0.0 && s1 < 0.0))) return std::nullopt;
        if (wide(p, q) && discontinuity(ev, p, q)) return std::nullopt;
        const double alpha = (0.0 - s0) / (s1 - s0);             // eqs 5.2 / 5.4
        return (1.0 - alpha) * p.position + alpha * q.position;  // eq 5.3
    }
    PolygonRoleContext c_;
};

class SilhouetteRole final : public EdgeRole {
public:
    using EdgeRole::EdgeRole;
    std::optional<glm::dvec3> cross(field::Evaluator& ev, const SamplePoint& p, const SamplePoint& q) const override {
        const double s0 = glm::dot(glm::normalize(p.gradient), c_.camera.view_vector(p.position));
        const double s1 = glm::dot(glm::normalize(q.gradient), c_.camera.view_vector(q.position));
        return zero(ev, p, q, s0, s1);
    }
};

class CurvatureRole final : public EdgeRole {
public:
    using EdgeRole::EdgeRole;
    std::optional<glm::dvec3> cross(field::Evaluator& ev, const SamplePoint& p, const SamplePoint& q) const override {
        // Flat parts (a disc's or a slab's faces) have H = 0 up to rounding,
        // whose sign means nothing: an end is flat when both H and K are
        // below the flat curvature (and its square), and an edge with a flat
        // end changes no sign (from a flat face onto a rounded edge H only
        // leaves zero). A saddle on the zero set of H has K well below zero
        // and counts.
        const double e = c_.flat_curvature;
        auto flat = [e](const SamplePoint& v) {
            return std::abs(v.mean_curvature) < e && std::abs(v.gaussian_curvature) < e * e;
        };
        if (flat(p) || flat(q)) return std::nullopt;
        return zero(ev, p, q, p.mean_curvature, q.mean_curvature);
    }
};

class CreaseRole final : public EdgeRole {
public:
    using EdgeRole::EdgeRole;
    std::optional<glm::dvec3> cross(field::Evaluator& ev, const SamplePoint& p, const SamplePoint& q) const override {
        return wide(p, q) ? discontinuity(ev, p, q) : std::nullopt;
    }
};

template <class R>
BehaviourInfo role(std::string name, FeatureKind kind, int rank) {
    BehaviourInfo info{std::move(name), 1, kind, false, rank, false, nullptr};
    info.make_role = [](const PolygonRoleContext& c) { return std::make_unique<R>(c); };
    return info;
}

}  // namespace

void register_polygon_roles(BehaviourRegistry& registry) {
    registry.add(role<SilhouetteRole>("polygon_silhouette", FeatureKind::silhouette, 0));
    registry.add(role<CreaseRole>("polygon_crease", FeatureKind::crease, 1));
    registry.add(role<CurvatureRole>("polygon_curvature", FeatureKind::curvature, 2));
}

}  // namespace smarticles::agents
