#pragma once
// What every smarticle does with the field: move onto the surface, compare
// gradients, and close in on a discontinuity between two straddle points.

#include "blackboard/feature.hpp"
#include "field/evaluator.hpp"

#include <glm/glm.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>

namespace smarticles::agents {

/// A point with its field sample.
struct SurfacePoint {
    glm::dvec3 position{0.0};
    double value = 0.0;
    glm::dvec3 gradient{0.0};
    std::uint64_t part = 0;  ///< field::Sample::part
    /// A crease line's point lies on two parts: part is one side's, this
    /// the other side's (none elsewhere).
    std::optional<std::uint64_t> other_part = std::nullopt;

    static SurfacePoint at(const glm::dvec3& p, const field::Sample& s) { return {p, s.value, s.gradient, s.part}; }
};

/// The part two samples share (a silhouette point found between them lies
/// on it), or none when they differ.
inline std::optional<blackboard::LineParts> common_part(const SurfacePoint& a, const SurfacePoint& b) {
    if (a.part != b.part) return std::nullopt;
    return blackboard::LineParts{a.part, a.part};
}
/// The two parts that meet at a discontinuity between a and b.
inline blackboard::LineParts crease_parts(const SurfacePoint& a, const SurfacePoint& b) { return {a.part, b.part}; }

/// Surface correction (SPEC §2.4's reading of eq 2.23): Newton steps
/// p ← p − (f − iso)∇f/|∇f|², at most `steps`, until |f − iso| < tolerance.
/// Where Newton zigzags (in a concave crease the gradient turns by more
/// than 45° while the residual does not halve), the rest of the steps are
/// Newton steps for the crease line itself, onto both parts at once.
/// `hessian`, when given, receives the Hessian at the point returned,
/// taken with its sample at no extra evaluation (zero where the point is
/// the crease Newton's, whose samples take none).
SurfacePoint correct_to_surface(field::Evaluator& ev, glm::dvec3 p, int steps, double tolerance = 1e-12,
                                glm::dmat3* hessian = nullptr);
/// The same from p with its sample already taken (`at_p`, from ev at p):
/// one evaluation fewer, the same point to the bit.
SurfacePoint correct_to_surface(field::Evaluator& ev, const glm::dvec3& p, const field::Sample& at_p, int steps,
                                double tolerance = 1e-12);

/// The least step s onto two planes at once, g1·s = r1 and g2·s = r2 (a
/// Newton step for two equations in three unknowns); nothing where the
/// planes are parallel (their normals within 1e-12 of it, relatively).
inline std::optional<glm::dvec3> least_step(const glm::dvec3& g1, double r1, const glm::dvec3& g2, double r2) {
    const double aa = glm::dot(g1, g1), ab = glm::dot(g1, g2), bb = glm::dot(g2, g2);
    const double det = aa * bb - ab * ab;
    if (!(det > 1e-12 * aa * bb)) return std::nullopt;
    return ((bb * r1 - ab * r2) / det) * g1 + ((aa * r2 - ab * r1) / det) * g2;
}

/// The distance from x to the segment from a to b.
inline double distance_to_segment(const glm::dvec3& x, const glm::dvec3& a, const glm::dvec3& b) {
    const glm::dvec3 ab = b - a;
    const double l2 = glm::dot(ab, ab);
    const double t = l2 > 0.0 ? std::clamp(glm::dot(x - a, ab) / l2, 0.0, 1.0) : 0.0;
    return glm::length(a + t * ab - x);
}

/// v / |v|, or zero for a vanishing v.
inline glm::dvec3 unit_or_zero(const glm::dvec3& v) {
    const double l = glm::length(v);
    return l > 1e-300 ? v / l : glm::dvec3(0.0);
}

/// An orthonormal basis (t1, t2) of the plane perpendicular to g.
void tangent_basis(const glm::dvec3& g, glm::dvec3& t1, glm::dvec3& t2);

/// How two parts meet at a crease, which says on which side of it each part
/// is the surface.
enum class Junction : std::uint8_t {
    groove,  ///< a union (max, concave): each part is the surface away from the other
    edge,    ///< an intersection or a difference (min, convex): towards the other
};

/// How the parts of gradients ga and gb meet at the crease point p: one
/// sample `distance` from p in a's tangent plane, away from b.
Junction junction_at(field::Evaluator& ev, const glm::dvec3& p, const glm::dvec3& ga, const glm::dvec3& gb,
                     double distance);

/// A point of the part with gradient `own`, `distance` from `at` on the
/// crease it shares with the part of gradient `other`: in own's tangent
/// plane, perpendicular to the crease, on the side where own's part is the
/// surface (away from the other part in a groove, towards it at an edge);
/// corrected to the surface.
SurfacePoint step_off(field::Evaluator& ev, const glm::dvec3& at, const glm::dvec3& own, const glm::dvec3& other,
                      double distance, int steps, Junction junction = Junction::groove);

/// Where three parts meet (a triple junction, f_a = f_b = f_c = iso):
/// Newton's method from the parts' samples `parts` (one point and gradient
/// each, near the junction). Each iteration takes the point where the three
/// linearised surfaces meet and samples every part afresh beside it, in the
/// part's own tangent plane on the side where it is the surface (away from
/// the other two in a groove, towards them at an edge), as far as the first
/// step was long, then a quarter of the last step, but at most `beside`.
/// The samples are not corrected to the surface (one evaluation each): a
/// part's plane is its linearisation where it was sampled, on the surface
/// or off it. Nothing when the planes are (nearly) dependent, when a fresh
/// sample lands on another part (its gradient turns by more than
/// `max_turn` from the part's), when the estimate leaves `reach` of where it
/// started, or when it does not settle to `precision` on the surface.
struct TripleJunction {
    SurfacePoint point;     ///< on the surface, where the three meet
    SurfacePoint parts[3];  ///< the last samples of the parts beside it
};
std::optional<TripleJunction> triple_junction(field::Evaluator& ev, const SurfacePoint (&parts)[3], Junction junction,
                                            double reach, double beside, double precision, double max_turn);

/// Angle between two gradients (0 when either vanishes).
double gradient_angle(const glm::dvec3& a, const glm::dvec3& b);

/// Its cosine (1 when either vanishes): to compare angles without the arc
/// cosine, a larger cosine being a smaller angle.
inline double gradient_cosine(const glm::dvec3& a, const glm::dvec3& b) {
    const double l = glm::length(a) * glm::length(b);
    return l > 0.0 ? std::clamp(glm::dot(a, b) / l, -1.0, 1.0) : 1.0;
}

/// Whether m's gradient is nearer a's than b's (in angle).
inline bool resembles(const glm::dvec3& m, const glm::dvec3& a, const glm::dvec3& b) {
    return gradient_cosine(m, a) > gradient_cosine(m, b);
}

/// Whether m is on own's part of the crease between the parts of own and
/// other: where those two are told apart by Sample::part (a crease of a
/// union, intersection or difference), by the part alone, whatever the
/// angles; else (a crease within one part, as a sharp Ricci blend makes)
/// by its gradient, within `max_turn` of own's.
inline bool on_part(const SurfacePoint& m, const SurfacePoint& own, const SurfacePoint& other, double max_turn) {
    if (own.part != other.part) return m.part == own.part;
    return gradient_cosine(m.gradient, own.gradient) >= std::cos(max_turn);
}

/// Which of the parts of a and b m is on: 0 for a's, 1 for b's, -1 for
/// neither (a third part). By Sample::part where a and b differ in it;
/// else by the gradient, the nearer of the two within `max_turn`.
inline int part_of(const SurfacePoint& m, const SurfacePoint& a, const SurfacePoint& b, double max_turn) {
    if (a.part != b.part) return m.part == a.part ? 0 : m.part == b.part ? 1 : -1;
    const double ca = gradient_cosine(m.gradient, a.gradient), cb = gradient_cosine(m.gradient, b.gradient);
    if (std::max(ca, cb) < std::cos(max_turn)) return -1;
    return ca >= cb ? 0 : 1;
}

/// Whether the unit normal at q is, within `tolerance` radians, what the
/// surface's curvature at p and q predicts along the chord from p: the
/// normal's derivative along a unit tangent t is P H t / |∇f| (P the
/// projection onto the tangent plane, H the Hessian), integrated by the
/// trapezoid rule (error of third order in the chord). A discontinuity
/// between them turns the normal by its dihedral angle more.
bool turns_smoothly(const SurfacePoint& p, const glm::dmat3& hp, const SurfacePoint& q, const glm::dmat3& hq,
                    double tolerance);

/// Whether the normal turns from p to q as the surface's curvature at both
/// ends predicts, within `tolerance` radians, over a chord too long for
/// turns_smoothly's trapezoid (a voxel's mesh edge over a turn of 30° or
/// more). The normal's rotation, as a vector (axis times angle), is
/// compared with the average at the ends of its rate n × (P H t / |∇f|)
/// along the chord's unit tangent t there, times the arc length (the chord
/// over sinc of half the angle, as on a circle): exact on a sphere or a
/// cylinder whatever the chord. A discontinuity between them rotates the
/// normal by its dihedral angle more. bend_mismatch is the length of the
/// difference between the two rotation vectors (radians; π where a
/// gradient vanishes).
double bend_mismatch(const SurfacePoint& p, const glm::dmat3& hp, const SurfacePoint& q, const glm::dmat3& hq);
inline bool bends_smoothly(const SurfacePoint& p, const glm::dmat3& hp, const SurfacePoint& q, const glm::dmat3& hq,
                           double tolerance) {
    return bend_mismatch(p, hp, q, hq) < tolerance;
}

/// The straddle function t(p, q) of §5.6.2: the gradients differ by more
/// than the threshold angle.
inline bool straddles(const glm::dvec3& ga, const glm::dvec3& gb, double threshold) {
    return gradient_angle(ga, gb) > threshold;
}

/// §5.6.2: converges on a discontinuity between two surface points whose
/// gradients straddle it. The midpoint, corrected to the surface, replaces
/// the end whose gradient it resembles, until the bracket is shorter than
/// `precision`. Across a discontinuity the bracket's gradients keep their
/// angle however small the bracket; over a smooth but strongly curved part
/// the angle vanishes with it: the answer is a discontinuity only when the
/// final bracket's gradients still differ by `confirm_angle`.
/// With `planes`, once the bracket is half its first length, rounds of
/// the two ends' tangent-plane estimate take over from bisection: two
/// probes either side of where the planes meet shrink the bracket about
/// tenfold a round; a round that does not halve it gives bisection the
/// next halving. The answers are the same within `precision`; the
/// evaluations about half for a mesh edge across a crease.
struct Discontinuity {
    SurfacePoint point;        ///< on the surface, within the final bracket
    SurfacePoint left, right;  ///< the final straddle points
};
std::optional<Discontinuity> find_discontinuity(field::Evaluator& ev, const SurfacePoint& a, const SurfacePoint& b,
                                                double confirm_angle, double precision, int surface_steps = 8,
                                                int max_steps = 40, bool planes = false);

}  // namespace smarticles::agents
