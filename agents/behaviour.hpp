#pragma once
// Behaviours: what differs between smarticles (§4.3, §5.4). The loop every
// smarticle runs — sense, decide, act, once a step — is written once
// (agents/team.hpp); a behaviour supplies only
//   begin    where its team starts from a seed (false: nothing to follow)
//   propose  each member's proposed move, from the state at the start of
//            the step (members step in lockstep: all propose, then all move)
//   settle   the corrections that need the whole team's proposals (dual
//            tracking's crossing and racetrack corrections, its feature
//            point), or a retry with a shorter step
//   terminates  its own termination criteria, beyond the common ones
//   moved    what it learns once the team moved (the next step's state) and
//            the feature points it notices on the way
//   finish   what it notices where a path ended
// Behaviours are made per task by a factory registered under a name; the
// manager schedules them by name and knows none of their types.

#include "agents/smarticle.hpp"
#include "agents/tracing.hpp"

#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles::agents {

/// A team of smarticles that step together (§4.3.3); member 0 leads.
class Team {
public:
    explicit Team(std::vector<Smarticle*> members) : members_(std::move(members)) {}
    [[nodiscard]] std::size_t size() const { return members_.size(); }
    Smarticle& operator[](std::size_t i) { return *members_[i]; }
    const Smarticle& operator[](std::size_t i) const { return *members_[i]; }
    Smarticle& leader() { return *members_.front(); }
    field::Evaluator& evaluator() { return members_.front()->evaluator(); }

private:
    std::vector<Smarticle*> members_;
};

/// What settle() made of the team's proposals.
enum class Settled : std::uint8_t {
    ok,     ///< the proposals stand (possibly corrected)
    retry,  ///< propose again (the behaviour shortened its step)
    lost,   ///< the feature is lost here; the proposals' `ended` says why
};

class Behaviour {
public:
    virtual ~Behaviour() = default;

    /// Places the team at its start from a seed: every member start()s.
    /// Returns the line's first point, or nullopt when there is nothing to
    /// follow here.
    virtual std::optional<SurfacePoint> begin(Team& team, const glm::dvec3& seed) = 0;
    /// Traced both ways from the start (true), or one way only.
    [[nodiscard]] virtual bool both_ways() const { return true; }
    /// The other way from the start: every member jump()s back to it.
    virtual void turn(Team& team) = 0;

    /// Member m's proposed move, from the team's state at the start of the
    /// step: mates' positions are those of the last move (lockstep).
    virtual Proposal propose(Team& team, std::size_t member) = 0;
    /// Joint corrections once every member proposed.
    virtual Settled settle(Team& team, std::span<Proposal> proposals) { return Settled::ok; }
    /// The behaviour's own termination criteria (Termination::none: go on).
    [[nodiscard]] virtual Termination terminates(const Team& team, std::span<const Proposal> proposals) const {
        return Termination::none;
    }
    /// The team moved to the proposals: update the next step's state and
    /// notice() feature points met on the way.
    virtual void moved(Team& team, std::span<const Proposal> proposals) = 0;
    /// A path of the team ended (one way) for `why`.
    virtual void finish(Team& team, Termination why) {}
};

class EdgeDiscontinuities;  // agents/polygon_processor.cpp

/// What a polygon-processing role needs (§5.3).
struct PolygonRoleContext {
    const field::Camera& camera;
    double crease_angle = 0.5236;   ///< gradient angle above which an edge may cross a discontinuity (radians)
    double confirm_angle = 0.0524;  ///< ... confirmed when the bisection's final bracket keeps this angle
    double flat_curvature = 0.0;    ///< |H| (and √|K|) below this is flat: no sign to change (1/length)
    int surface_steps = 8;
    int crease_steps = 24;
    bool shallow_creases = true;  ///< see PolygonProcessingOptions::shallow_creases
    /// The discontinuities found on mesh edges so far in this scan, shared
    /// by every role and voxel (null: each search is made where asked).
    EdgeDiscontinuities* discontinuities = nullptr;

    /// Whether the gradient jumps between an edge's end points, and where
    /// (§5.6.2: bisection to a thousandth of the edge). Each edge is
    /// searched once per scan, whichever role or voxel asks first: an edge
    /// on a voxel face belongs to both voxels, and the silhouette and
    /// curvature roles ask about every crease edge their sign changes on.
    std::optional<glm::dvec3> discontinuity(field::Evaluator& ev, const blackboard::SamplePoint& p,
                                            const blackboard::SamplePoint& q) const;
    /// Whether the edge from p to q may cross a discontinuity: its end
    /// points' gradients differ by more than crease_angle, or by less but
    /// not as the curvature at its ends predicts (a shallow crease, whose
    /// dihedral angle with the surface's own turn stays under crease_angle;
    /// known only from the shared searches' record of the vertices'
    /// Hessians).
    bool wide(const blackboard::SamplePoint& p, const blackboard::SamplePoint& q) const;
};

/// A polygon-processing role (§3.6.4, §5.3): the smarticle of the first team
/// that scans the rough mesh's edges for one kind of feature. Its sense is
/// the edge's two vertex samples, its decision whether its feature crosses
/// the edge, its act identifying the crossing.
class PolygonRole {
public:
    virtual ~PolygonRole() = default;
    /// The crossing of its feature on the mesh edge from p to q (p the
    /// edge's lower end, so that both triangles get the same point), if any.
    virtual std::optional<glm::dvec3> cross(field::Evaluator& ev, const blackboard::SamplePoint& p,
                                            const blackboard::SamplePoint& q) const = 0;
};

struct SteeringSettings;  // agents/steering.hpp

/// What a factory gets to make a behaviour for one task.
struct BehaviourContext {
    const field::Camera& camera;
    const TraceSettings& settings;
    std::uint64_t seed = 1;  ///< the task's own random seed (the run's seed and the task number)
    /// A stroke or flock task's steering (null: the defaults, with the trace settings' step).
    const SteeringSettings* steering = nullptr;
};

/// A behaviour by name: how many smarticles its team has, what its paths
/// become, how the manager ranks its tasks, and its factory.
struct BehaviourInfo {
    std::string name;
    std::size_t team_size = 1;
    /// The line kind its paths are kept as (FeatureKind::user: kept as
    /// user lines when `keeps_line`, else only sampled).
    FeatureKind kind = FeatureKind::user;
    bool keeps_line = true;
    /// The order of the prioritised task list (§3.5.3): lower ranks first.
    int rank = 10;
    /// Its smarticles sample curvature on their paths (§4.3.6: one more
    /// evaluation a step, the closed-form Hessian), for its own use and the
    /// voxels' statistics.
    bool samples_curvature = true;
    /// A path behaviour's factory (tasks on the task list) ...
    std::function<std::unique_ptr<Behaviour>(const BehaviourContext&)> make;
    /// ... or a polygon-processing role's (the first team, before any task).
    std::function<std::unique_ptr<PolygonRole>(const PolygonRoleContext&)> make_role = nullptr;
};

/// Names to behaviours. The built-in ones are in builtin_behaviours();
/// embedders add their own.
class BehaviourRegistry {
public:
    /// @throw std::invalid_argument for an empty name, a name taken, a team
    /// size of 0 or no factory
    void add(BehaviourInfo info);
    [[nodiscard]] const BehaviourInfo* find(std::string_view name) const;
    /// @throw std::out_of_range naming the behaviour when it is not registered
    [[nodiscard]] const BehaviourInfo& at(std::string_view name) const;
    /// The path behaviour that traces lines of a kind: the lowest-ranked one
    /// registered with that kind and keeps_line (null if none).
    [[nodiscard]] const BehaviourInfo* tracer_for(FeatureKind kind) const;
    /// The polygon-processing roles, by rank (then name).
    [[nodiscard]] std::vector<const BehaviourInfo*> polygon_roles() const;
    [[nodiscard]] std::vector<std::string> names() const;

private:
    std::map<std::string, BehaviourInfo, std::less<>> by_name_;
};

/// The built-in behaviours: "silhouette" (contour tracing of n·V = 0),
/// "curvature" (H = 0), "crease" (dual tracking, a team of two), "explore"
/// (under-sampled voxels), "stroke" (a steered path, §5.4), "flock" (six
/// flocking smarticles, §5.5), and the polygon-processing roles
/// "polygon_silhouette", "polygon_crease" and "polygon_curvature".
const BehaviourRegistry& builtin_behaviours();
/// The built-in behaviours registered into a registry (to extend them).
void register_builtin_behaviours(BehaviourRegistry& registry);

/// The smarticle's loop (§4.1), written once for every behaviour: from the
/// seed, each step the team proposes (lockstep), each member senses, decides
/// and acts — identify feature point, report to the blackboard, communicate
/// with its team, move — until the leader decides to stop; then the other
/// way from the start when the behaviour says so. The line is the chain of
/// the proposals' line points.
TraceOutcome run_team(Team& team, Behaviour& behaviour, const glm::dvec3& seed);

}  // namespace smarticles::agents
