#pragma once
// The dual tracking algorithm (§5.6.2, §5.7.1, eqs 5.14–5.16): a team of two
// smarticles walks either side of a discontinuity (crease, CSG junction),
// and the feature point between them is found again at every step.
//
//   D  = ∇f(p_left) × ∇f(p_right), normalised, scaled by κ_step and oriented
//        like the previous step (eq 5.14 with SPEC §2.4's erratum)
//   p′ = p + D, then the crossing correction (a side that crossed the
//        feature is moved back by ±(p_left − p_right)), the racetrack
//        correction (the right point into the plane through the left one
//        perpendicular to D), surface correction
//   p_f between the straddle points: Newton's method for the crease line,
//        with bisection (§5.6.2) where it does not settle
//   W  = (p_f − p)/|p_f − p| · (|p_f − p| − κ_dist), p ← p + W (eqs 5.15–5.16)
// The line is the chain of p_f. The team stops when the points no longer
// straddle (the feature ended), when it loops, when it meets a crease traced
// before, when it leaves the model or at the step limit; a line that does not
// loop is traced both ways. Both smarticles sample on their own paths and
// identify silhouette crossings there (n·V changing sign between steps).
//
// In a deep groove the moved straddle points fall onto one part: then they
// are placed again, each in its own part's tangent plane perpendicular to D,
// κ from the predicted feature point. Which part a sample is on is its
// field::Sample::part where the two sides' parts differ in it (the creases
// of unions, intersections and differences), and its gradient elsewhere (a
// crease within one part, as a sharp Ricci blend makes: within 30° of a
// side's). A step whose sides leave their parts (a third part close by
// took a side) is refused, so that the team does not follow another
// crease. Where a side landed on a third part, the crease ends where the
// three parts meet: that junction is found by Newton's method for the three
// surfaces (triple_junction) and is the line's last point, so that the
// creases meeting there all end on one point; the two creases the third
// part shares with the sides leave it along the cross products of the
// parts' gradients, and a point on each is noticed for other teams. Where
// no junction is in reach, the team halves its step and closes in, and
// where the crease ended the creases branching off on a ring one step
// around the end are identified for other teams.

#include "agents/behaviour.hpp"

#include <random>

namespace smarticles::agents {

class DualTracker {
public:
    DualTracker(const field::Camera& camera, const TraceSettings& settings) : camera_(camera), s_(settings) {}

    /// Traces the crease nearest a seed with the team (left, right), through
    /// the smarticle's loop (run_team); `rng` jitters the probes that find
    /// the first straddle points.
    TraceOutcome trace(Smarticle& left, Smarticle& right, const glm::dvec3& seed, std::mt19937_64& rng) const;

    /// The behaviour of one task, its probes jittered from `seed`.
    std::unique_ptr<Behaviour> behaviour(std::uint64_t seed) const;

    /// κ_dist: how far each straddle point keeps from the feature.
    [[nodiscard]] double straddle_distance() const { return 0.25 * s_.step; }

    /// The straddle points either side of the feature, the feature point
    /// between, and how the two parts meet there (found at the first
    /// straddle, kept along the crease).
    struct Sides {
        SurfacePoint left, right, feature;
        Junction junction = Junction::groove;
    };
    /// The two sides placed again around `at`, each κ out in its own part's
    /// tangent plane (step_off), corrected to the surface; the feature point
    /// is left to the crease search between them (every caller locates it).
    Sides place(field::Evaluator& ev, const glm::dvec3& at, const glm::dvec3& g_left, const glm::dvec3& g_right,
               double kappa, Junction junction) const;
    std::optional<Sides> first_straddle(field::Evaluator& ev, const glm::dvec3& seed, std::mt19937_64& rng) const;
    /// The crossing correction: a side that crossed the feature since the
    /// step's start (it is now on the other side's part, part_of) goes back
    /// across it along the line between the straddle points, at most twice.
    void cross_back(field::Evaluator& ev, const SurfacePoint& from_left, const SurfacePoint& from_right,
                    SurfacePoint& left, SurfacePoint& right) const;
    /// The feature point between two straddle points, one on each part:
    /// Newton's method for the crease line where both parts meet (the least
    /// step onto both parts' tangent planes), each iteration with fresh
    /// samples of both parts beside the estimate (step_off, at twice the
    /// error the last planes leave there, their curvature times the
    /// squared distance to their samples, the junction telling which side
    /// each part is on, not corrected to the surface: a part's field is its
    /// own off the surface too, and its linearisation is what Newton
    /// needs): quadratic, stopping where four times that error is within a
    /// tenth of the precision, two
    /// evaluations per iteration, where bisection (find_discontinuity)
    /// takes a surface correction per halving. Nothing when it
    /// does not settle on the surface within the bracket with both parts
    /// still there and still meeting at the confirmation angle; the caller
    /// then bisects.
    /// The result's left and right are the last samples of the two parts
    /// (beside the point, not on the surface).
    /// `smooth`, when given, tells whether it settled on both parts' planes
    /// there and found them meeting at less than the confirmation angle.
    std::optional<Discontinuity> locate(field::Evaluator& ev, const SurfacePoint& left, const SurfacePoint& right,
                                        Junction junction, bool* smooth = nullptr) const;
    /// locate() where the two points straddle at the confirmation angle,
    /// and bisection (find_discontinuity) where it finds nothing, unless
    /// locate() found the two parts meeting smoothly there.
    std::optional<Discontinuity> locate_or_bisect(field::Evaluator& ev, const SurfacePoint& left,
                                                  const SurfacePoint& right, Junction junction) const;
    /// A silhouette between a member's samples a and b on its side of the
    /// crease. Where Sample::part tells the two sides apart (`other` is the
    /// other side's sample), a and b on the side's part are on one smooth
    /// surface however far the normal turns between them (a small crease
    /// circle turns it by tens of degrees a step); else the normal must turn
    /// by less than step_straddle_angle.
    void identify_silhouette(Smarticle& sm, const SurfacePoint& a, const SurfacePoint& b, const SurfacePoint& other) const;
    /// Crease points on a ring one step around a point where a crease
    /// ended: the creases that branch there.
    void identify_branches(Smarticle& sm, const SurfacePoint& end) const;
    /// The same where the crease ended at the junction of its two parts
    /// (parts[0], parts[1]) with a third (parts[2]): the creases the third
    /// shares with each of them leave the junction along the cross products
    /// of their gradients, and a point on each, a step out, is noticed
    /// without a probe (a step, not less: the two creases that end at the
    /// junction cover points around it, so that a point nearer would be
    /// taken as traced).
    void notice_branches(Smarticle& sm, const SurfacePoint& junction, const SurfacePoint (&parts)[3],
                         Junction kind) const;
    const TraceSettings& settings() const { return s_; }

private:
    const field::Camera& camera_;
    const TraceSettings& s_;
};

}  // namespace smarticles::agents
