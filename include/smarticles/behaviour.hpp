#pragma once
/// @file
/// @brief Behaviours of the embedder's own: what a team of smarticles does
/// on the surface, registered by name and run by the engine like the
/// built-in ones.
///
/// The loop every smarticle runs is the library's: from a seed, each step
/// every member of the team proposes a move (in lockstep: all propose from
/// the state at the start of the step, then all move), senses the
/// blackboard and the lines traced so far, and decides whether to move or
/// stop — back at its start (a closed line), into a line of its kind
/// traced before, out of the model's bounds, after too many steps. A
/// Behaviour supplies only what differs, in the calls of the path's life:
///
/// | call         | when                                                    |
/// |--------------|---------------------------------------------------------|
/// | begin()      | once, at the seed: where the team starts (or nothing)   |
/// | propose()    | every step, every member: its proposed move             |
/// | settle()     | every step, once all proposed: joint corrections, retry |
/// | terminates() | every step: the behaviour's own reasons to stop         |
/// | moved()      | every step the team moved: the next step's state        |
/// | finish()     | at each end of the path                                 |
/// | turn()       | between the two ways, when both_ways()                  |
///
/// A path becomes a line of the result (Result::lines, stage traced) of the
/// kind it was registered with. Behaviours are made per task by the
/// factory of their BehaviourInfo; the run asks for them by name, either
/// through RunOptions::tasks (the host's seeds) or, for a behaviour whose
/// kind is traced automatically, by the feature points the run finds.
///
/// @code
/// smarticles::Behaviours behaviours;  // the built-in ones, and:
/// behaviours.add({.name = "plane_path", .team_size = 1, .rank = 5,
///                 .samples_curvature = false,
///                 .make = [](const smarticles::BehaviourContext& c) {
///                     return std::make_unique<PlanePath>(c.step); }});
/// smarticles::RunOptions o;
/// o.behaviours = &behaviours;
/// o.automatic = false;                       // only the tasks below
/// o.tasks = {{"plane_path", {1.0, 0.0, 0.4}}};
/// const smarticles::Result r = model.run(o);
/// @endcode
///
/// Threading: the factory is called from the run's worker threads, for
/// many tasks at once, so it must be safe to call concurrently (a lambda
/// that captures values is). Each Behaviour it makes serves one task on one
/// thread at a time and is destroyed when the task ends; it needs no lock.

#include <smarticles/camera.hpp>
#include <smarticles/result.hpp>
#include <smarticles/vec.hpp>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles {

/// @brief A point with the field's sample there.
struct SurfaceSample {
    Vec3 position{};  ///< where
    double value = 0.0;  ///< the field's value f (the surface is f = iso)
    Vec3 gradient{};  ///< ∇f (points into the model: fields decrease outwards)
    Vec3 normal{};    ///< the outward unit normal −∇f/|∇f|, zero where ∇f vanishes
};

/// @brief The field as a behaviour sees it: samples, surface projection and
/// curvature, counted in the run's field evaluations (Stats::field_evals).
///
/// A FieldProbe belongs to the team's task and its thread: it is valid
/// only during the Behaviour call that received it, and must not be kept.
class FieldProbe {
public:
    /// @brief The iso value of the surface.
    [[nodiscard]] double iso() const;
    /// @brief The bounds of where the field may exceed 0.
    [[nodiscard]] Box bounds() const;
    /// @brief Value, gradient and normal at p (one field evaluation).
    SurfaceSample sample(const Vec3& p);
    /// @brief The field's value at p (one field evaluation).
    double value(const Vec3& p);
    /// @brief p moved onto the surface by Newton steps
    /// p ← p − (f − iso)∇f/|∇f|², at most `steps` of them, until
    /// |f − iso| < tolerance (a step costs one evaluation). In a concave
    /// crease, where Newton zigzags, the last steps go onto both parts at
    /// once. The result says where it ended: compare its value with iso()
    /// to know whether it converged.
    SurfaceSample project(const Vec3& p, int steps = 12, double tolerance = 1e-12);
    /// @brief The mean curvature H of the iso-surface through p, with
    /// respect to the outward normal (a sphere of radius r has H = 1/r);
    /// seven field evaluations; 0 where the gradient vanishes.
    double mean_curvature(const Vec3& p);

    struct Impl;
    /// @brief The library's own view of the field (made by the library only).
    explicit FieldProbe(Impl& impl) : impl_(&impl) {}

private:
    Impl* impl_;
};

/// @brief A team of smarticles that step together; member 0 leads (its
/// proposals make the line).
///
/// Valid only during the Behaviour call that received it. A member number
/// outside the team is refused with an Error (Kind::options), which ends
/// the run.
class Team {
public:
    /// @brief Members of the team (BehaviourInfo::team_size).
    [[nodiscard]] std::size_t size() const;
    /// @brief The field, through the team's own evaluator.
    FieldProbe& field();
    /// @brief Starts member m's path at p (begin() only). A member begin()
    /// does not start starts where the line does.
    void start(std::size_t member, const SurfaceSample& p);
    /// @brief Where member m is: the last point of its path (the origin
    /// before it started).
    [[nodiscard]] Vec3 position(std::size_t member) const;
    /// @brief Steps member m took so far, both ways.
    [[nodiscard]] std::uint64_t steps(std::size_t member) const;
    /// @brief A feature point member m met on its way (in moved() or
    /// finish()): the member identifies it on the blackboard and, in the
    /// automatic run, when no line of that kind covers it, the run starts
    /// the behaviour that traces that kind there.
    void notice(std::size_t member, LineKind kind, const Vec3& position);

    struct Impl;
    /// @brief The library's own team (made by the library only).
    explicit Team(Impl& impl) : impl_(&impl) {}

private:
    Impl* impl_;
};

/// @brief Why a path ended.
enum class Termination : std::uint8_t {
    none,             ///< not ended: go on
    looped,           ///< back at its start: a closed line
    lost,             ///< the behaviour could not hold its feature
    hit_crease,       ///< ran into a discontinuity of the gradient
    hit_traced,       ///< ran into a line of its kind traced before
    feature_ended,    ///< the feature it followed ends here
    max_steps,        ///< too many steps
    left_model,       ///< left the model's bounds
    reached_sampled,  ///< entered a part of the surface paths sampled before
    met_task,         ///< reached the stretch of another task of its iteration (tasks of a kind share their lines)
    done,             ///< the behaviour's own goal reached (a length walked, a target)
};

/// @brief A member's proposed move, as propose() computed it.
struct Proposal {
    SurfaceSample point{};  ///< where the member moves
    /// The point the line records for this step (the leader's counts);
    /// none: `point`.
    std::optional<SurfaceSample> line_point{};
    bool converged = true;  ///< the behaviour's correctors held its feature (false: the path is lost here)
    bool crease = false;    ///< the step crossed a discontinuity of the gradient
    /// Why the feature ends here, when settle() returns Settled::lost or
    /// terminates() is not enough (Termination::none: it does not).
    Termination ended = Termination::none;
};

/// @brief What settle() made of the team's proposals.
enum class Settled : std::uint8_t {
    ok,     ///< the proposals stand (possibly corrected)
    retry,  ///< propose again (the behaviour shortened its step); at most 64 times a step
    lost,   ///< the feature is lost here; the leader's Proposal::ended says why (none: lost)
};

/// @brief A path behaviour: what its team does on the surface, one task.
class Behaviour {
public:
    virtual ~Behaviour() = default;

    /// @brief Places the team at its start from the task's seed: start()s
    /// the members it places (the others start at the returned point).
    /// @return the line's first point, or nullopt when there is nothing to
    /// follow from this seed (the task ends without a line)
    virtual std::optional<SurfaceSample> begin(Team& team, const Vec3& seed) = 0;
    /// @brief Whether a path that did not close is traced the other way
    /// from its start too (true), or one way only.
    [[nodiscard]] virtual bool both_ways() const { return true; }
    /// @brief The other way from the start: every member is back where it
    /// started; set up the walk the other way.
    virtual void turn(Team& team) { (void)team; }

    /// @brief Member `member`'s proposed move, from the team's state at the
    /// start of the step.
    virtual Proposal propose(Team& team, std::size_t member) = 0;
    /// @brief Joint corrections once every member proposed (`proposals[i]`
    /// is member i's, and may be changed).
    virtual Settled settle(Team& team, std::span<Proposal> proposals) {
        (void)team, (void)proposals;
        return Settled::ok;
    }
    /// @brief The behaviour's own reasons to stop before the move
    /// (Termination::none: go on; the library's own criteria still apply).
    [[nodiscard]] virtual Termination terminates(const Team& team, std::span<const Proposal> proposals) const {
        (void)team, (void)proposals;
        return Termination::none;
    }
    /// @brief The team moved to the proposals: update the next step's state.
    virtual void moved(Team& team, std::span<const Proposal> proposals) = 0;
    /// @brief A way of the path ended, for `why`.
    virtual void finish(Team& team, Termination why) { (void)team, (void)why; }
};

/// @brief What a factory gets to make a behaviour for one task.
struct BehaviourContext {
    Camera camera{};          ///< the run's camera
    double step = 0.05;       ///< the run's tracing step (model units; from the LOD and the resolution)
    double tolerance = 1e-7;  ///< the residual the built-in correctors aim for (|n·V|, |H| scaled)
    std::uint64_t seed = 1;   ///< the task's own random seed (from the run's seed and the task)
};

/// @brief A behaviour by name: its team, what its paths become, where its
/// tasks come in the run's order, and its factory.
struct BehaviourInfo {
    std::string name{};         ///< the name tasks ask for (unique in a registry)
    std::size_t team_size = 1;  ///< smarticles in its team, 1–16
    /// The kind of line its paths are kept as. A behaviour of kind
    /// silhouette, crease or curvature with a lower rank than the built-in
    /// one of that kind takes its place in the automatic run.
    LineKind kind = LineKind::user;
    bool keeps_line = true;  ///< its paths are kept as lines (false: they only sample the surface)
    /// Tasks run in the order of their behaviour's rank, lower first (the
    /// built-in ones: silhouette 0, crease 1, curvature 2, explore 3).
    int rank = 10;
    /// Its smarticles sample the curvature along their paths (six more
    /// field evaluations a step), for the blackboard's statistics.
    bool samples_curvature = true;
    /// Makes the behaviour for a task; called concurrently from the run's
    /// threads.
    std::function<std::unique_ptr<Behaviour>(const BehaviourContext&)> make{};
};

/// @brief A registry of behaviours by name: the built-in ones ("silhouette",
/// "crease", "curvature", "explore", and the polygon-processing roles the
/// run starts with) and the embedder's own.
///
/// Copies share nothing. A registry given to a run (RunOptions::behaviours)
/// must outlive it and not change during it; it may serve many runs at once.
class Behaviours {
public:
    /// @brief The built-in behaviours.
    Behaviours();
    /// @brief Ends the registry (after the runs that use it).
    ~Behaviours();
    /// @brief A copy of every registration; later changes to either are its own.
    Behaviours(const Behaviours& other);
    /// @brief Replaces the registrations by a copy of other's.
    Behaviours& operator=(const Behaviours& other);
    /// @brief Takes other's registrations; other may only be destroyed or assigned.
    Behaviours(Behaviours&& other) noexcept;
    /// @brief Takes other's registrations; other may only be destroyed or assigned.
    Behaviours& operator=(Behaviours&& other) noexcept;

    /// @brief Adds a behaviour.
    /// @throw Error (Kind::options) for an empty name, a name taken, a team
    /// size outside 1–16 or no factory
    void add(BehaviourInfo info);
    /// @brief Whether a behaviour of that name is registered.
    [[nodiscard]] bool contains(std::string_view name) const;
    /// @brief The names registered, sorted.
    [[nodiscard]] std::vector<std::string> names() const;

    struct Impl;
    /// @brief The library's own registry.
    [[nodiscard]] const Impl& impl() const { return *impl_; }

private:
    std::unique_ptr<Impl> impl_;
};

/// @brief A task the host asks for: a registered behaviour started at a seed.
struct BehaviourTask {
    std::string behaviour{};  ///< a name in the run's registry
    Vec3 seed{};              ///< where its team starts (begin() gets it)
};

}  // namespace smarticles
