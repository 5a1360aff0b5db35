#pragma once
// Steering (§5.4): the paths smarticles lay strokes and stipples along.
// A smarticle's velocity and position follow eqs 5.5–5.6,
//   v_{i+1} = v_i + s_i,  |v| ≤ v_max (the LOD's step),  p_{i+1} = p_i + v_{i+1},
// then the point is corrected to the surface (eq 2.23 with SPEC §2.4's
// erratum). The steering force comes from
//   flow fields (§5.4.2)  s = d − v (eq 5.7), d along the first or second
//                         principal direction or the contour direction
//                         n × V, oriented like the previous velocity
//   wander (§5.4.1)       d the current heading, plus a truncated random
//                         vector each step (seeded per smarticle)
//   path following (§5.4.3)  d along the plane through the start that holds
//                         the view vector and the camera's right, up or
//                         diagonal (normal n = V × s, eq 5.8), and the
//                         correction c = ((n·u) − τ)n (eq 5.9) that brings a
//                         point further than τ from the plane back to τ
//   seek (§5.4.5)         d towards a target in the tangent plane, landing
//                         on it once within a step
// The constrained behaviour (§5.4.4) ends a path where the next point would
// leave its region (the normal turned too far from the start's, the sign of
// H or K changed, a crease, a length walked, a region dense with strokes):
// binary subdivision of that step lands the path's last point near the
// region's boundary, and the step outside is not part of the path. Why a
// path ended: feature_ended (the normal angle, a curvature sign), hit_crease,
// hit_traced (dense with strokes), done (max_length walked, a seek's target
// reached), max_steps, lost (no surface where the step went).
//
// Cost per step: the surface correction's evaluations, one more for the
// curvature where principal directions or the curvature sign are used, a
// bisection (§5.6.2) where the gradient turns by more than the crease angle,
// and at a region's boundary one correction per subdivision.
//
// Threading: a Steerer, a behaviour and its settings belong to one task;
// the StrokeDensity they read is shared and must not change while tasks run.

#include "agents/behaviour.hpp"
#include "blackboard/illustration.hpp"

#include <cstdint>
#include <random>
#include <unordered_map>
#include <utility>
#include <vector>

namespace smarticles::agents {

/// The weights of eq 5.13 and the flockmates' neighbourhood (§5.5).
struct FlockWeights {
    double separation = 0.0, alignment = 0.0, cohesion = 0.0;
    double radius = 0.0;  ///< flockmates within this distance (0: 3 steps)
};

/// Points of strokes committed before, in a hashed grid: for the "region
/// already dense with paths" termination (§5.4.2, Fig 5.3). Read-only while
/// tasks run.
class StrokeDensity {
public:
    /// @throw std::invalid_argument unless cell > 0
    explicit StrokeDensity(double cell);
    void add(const glm::dvec3& p);
    /// Points within `radius` of p.
    [[nodiscard]] std::size_t count_near(const glm::dvec3& p, double radius) const;
    [[nodiscard]] std::size_t size() const { return size_; }
    [[nodiscard]] double cell() const { return cell_; }

private:
    struct Key {
        std::int64_t i, j, k;
        friend bool operator==(const Key&, const Key&) = default;
    };
    struct KeyHash {
        std::size_t operator()(const Key& k) const;
    };
    Key key(const glm::dvec3& p) const;
    double cell_;
    std::size_t size_ = 0;
    std::unordered_map<Key, std::vector<glm::dvec3>, KeyHash> cells_;
};

/// What steers a path and where it ends.
struct SteeringSettings {
    blackboard::StrokeDirection direction = blackboard::StrokeDirection::principal1;
    double step = 0.05;                 ///< v_max, from the LOD (eq 5.5's bound)
    std::size_t max_steps = 30;         ///< per way
    double max_normal_angle = 1.0472;   ///< 60°: angle between start and current normal; <= 0: off
    bool stop_at_curvature_sign = false;  ///< H or K changes sign from the start's (convex/concave region)
    bool stop_at_crease = true;         ///< gradient angle between steps above crease_angle, confirmed a discontinuity
    double crease_angle = 0.1309;
    double max_length = 0.0;            ///< path length from the start (distance from a feature line); 0: none
    double tolerance = 0.0;             ///< τ of plane paths (eq 5.9); 0: a quarter step
    double wander = 0.5;                ///< |truncated random vector| as a fraction of step
    glm::dvec3 target{0.0};             ///< seek: the target point
    int subdivisions = 4;               ///< binary-subdivision arrival at a region's boundary
    const StrokeDensity* density = nullptr;  ///< dense-region termination (null: off)
    double density_radius = 0.0;        ///< 0: one step
    std::size_t density_limit = 0;      ///< stop where count_near(p, density_radius) >= this (0: off)
    FlockWeights flock;
    double flock_spread = 0.0;          ///< members start on a ring of this radius round the seed (0: one step)
    bool both_ways = true;              ///< trace the other way from the seed too (not for seek/flock)
};

/// Normal curvature along a tangent direction: k1 cos²θ + k2 sin²θ, θ from
/// dir1 (Euler's formula; the sign of field::Curvature).
double normal_curvature(const field::Curvature& c, const glm::dvec3& direction);

/// A short stroke at a point along a principal direction (§6.2.4): the
/// point projected onto the surface, then walked ± length/2 along the
/// principal direction field (oriented step to step, the heading kept at
/// umbilics), each point corrected to the surface; `points` points in
/// order, equally spaced (the polyline's segments within 1e-4 of
/// length / (points − 1)). Its length shrinks where the surface is curved:
/// length / (1 + length·|k|), k the normal curvature along the direction
/// at the centre. Empty when the centre or a point does not come onto the
/// surface (|f − iso| > 1e-6).
/// @throw std::invalid_argument for a direction other than principal1 or
/// principal2, a length that is not positive or fewer than 2 points
std::vector<SurfacePoint> centroid_stroke(field::Evaluator& ev, const glm::dvec3& centre,
                                          blackboard::StrokeDirection principal, double length, int points,
                                          int surface_steps = 12);

/// Pairs (start, target) for seek strokes between two paths (§5.4.5,
/// Fig 5.7): `count` points at equal arc-length fractions along a and along
/// b, each in its own order, the ends included (one pair: the middles).
std::vector<std::pair<glm::dvec3, glm::dvec3>> between_pairs(const std::vector<glm::dvec3>& a,
                                                             const std::vector<glm::dvec3>& b, std::size_t count);

/// One smarticle's steered path (§5.4): its position, velocity and start,
/// the steering of its next velocity, and the constrained step. A stroke's
/// behaviour drives one; a flock drives one per member and adds the
/// flocking forces between steering and the step (§5.5).
class Steerer {
public:
    /// @throw std::invalid_argument for a direction a path cannot follow
    /// (centroid strokes are made by centroid_stroke)
    Steerer(const field::Camera& camera, const TraceSettings& trace, const SteeringSettings& settings,
            std::uint64_t seed);

    /// Starts at the surface point nearest `at`. False when there is no
    /// surface there or the start is dense with strokes already.
    bool begin(field::Evaluator& ev, const glm::dvec3& at);
    /// Back at the start, heading the other way.
    void reverse();

    /// The next velocity from steering alone (eqs 5.5, 5.7 and the wander),
    /// in the tangent plane, at most v_max. Draws the wander's random vector.
    glm::dvec3 steer(field::Evaluator& ev);
    /// The constrained step with velocity v: the proposal for the next
    /// point, the last one landed near the region's boundary when the full
    /// step leaves it (the path then ends at the next propose()), or an
    /// ended proposal. Keeps the next state for accept().
    Proposal step(field::Evaluator& ev, const glm::dvec3& v);
    /// The path ended already: why (Termination::none while it goes on).
    /// Checks the steps per way and a seek's arrival.
    [[nodiscard]] Termination ended() const;
    /// The team moved to the last step(): it becomes the current state.
    void accept();

    [[nodiscard]] const SurfacePoint& position() const { return cur_.p; }
    [[nodiscard]] const glm::dvec3& velocity() const { return cur_.v; }
    [[nodiscard]] const SurfacePoint& start() const { return p0_; }
    [[nodiscard]] const SteeringSettings& settings() const { return s_; }
    /// The unit direction the steering wants at the current point (d of
    /// eq 5.7 over v_max), oriented like the current velocity.
    glm::dvec3 desired(field::Evaluator& ev);
    /// The plane of a path-following stroke through the start (unit normal;
    /// zero for other directions).
    [[nodiscard]] const glm::dvec3& plane_normal() const { return plane_n_; }
    [[nodiscard]] double tolerance() const { return tau_; }
    /// Whether a path-following smarticle is held within τ of its plane
    /// (eq 5.9; the default). Flock members are not: their plane gives the
    /// steering direction only, since holding them would undo the flocking
    /// (§5.5, Fig 5.11).
    void hold_plane(bool hold) { hold_plane_ = hold; }

private:
    struct State {
        SurfacePoint p;
        glm::dvec3 v{0.0};
        std::optional<field::Curvature> k;  ///< at p, once needed
        double travelled = 0.0;
        bool arrived = false;               ///< a seek landed on its target
    };
    enum class CreaseCheck : std::uint8_t { confirm, angle, off };
    std::optional<SurfacePoint> land(field::Evaluator& ev, const glm::dvec3& from, const glm::dvec3& v) const;
    Termination outside(field::Evaluator& ev, const SurfacePoint& from, const SurfacePoint& q, double travelled,
                        std::optional<field::Curvature>& kq, CreaseCheck crease) const;
    [[nodiscard]] bool needs_curvature() const;
    const field::Curvature& curvature_here(field::Evaluator& ev);
    glm::dvec3 initial_heading(field::Evaluator& ev);
    glm::dvec3 truncated_random();
    glm::dvec3 tangent(const glm::dvec3& x) const;

    field::Camera camera_;
    TraceSettings trace_;
    SteeringSettings s_;
    std::mt19937_64 rng_;
    double tau_ = 0.0;
    glm::dvec3 plane_s_{0.0}, plane_n_{0.0};
    bool hold_plane_ = true;
    SurfacePoint p0_, target_;
    std::optional<field::Curvature> k0_;
    glm::dvec3 h0_{0.0};  ///< the first step's heading (forward)
    State cur_, next_;    ///< the current state, and the one the last step() proposed
    std::size_t steps_ = 0;
    Termination pending_ = Termination::none, next_pending_ = Termination::none;
};

/// Steered strokes (§5.4), one smarticle a path.
class Steering {
public:
    Steering(const field::Camera& camera, const TraceSettings& trace, const SteeringSettings& settings)
        : camera_(camera), trace_(trace), s_(settings) {}
    /// The behaviour of one task; its wander drawn from `seed`. Traced both
    /// ways when the settings say so, except seek paths.
    /// @throw std::invalid_argument as Steerer
    std::unique_ptr<Behaviour> behaviour(std::uint64_t seed) const;

private:
    field::Camera camera_;
    TraceSettings trace_;
    SteeringSettings s_;
};

/// The settings of a "stroke" or "flock" task: the context's, or the
/// defaults with the trace settings' step.
SteeringSettings steering_settings(const BehaviourContext& context);

/// A smarticle's own random seed from its task's seed and its member index.
std::uint64_t member_seed(std::uint64_t task_seed, std::size_t member);

}  // namespace smarticles::agents
