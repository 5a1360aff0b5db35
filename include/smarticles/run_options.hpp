#pragma once
/// @file
/// @brief How a run is done: threads, seed, detail, budgets and callbacks.

#include <smarticles/behaviour.hpp>
#include <smarticles/camera.hpp>
#include <smarticles/style.hpp>

#include <tbb/task_arena.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace smarticles {

struct Line;

/// @brief How far a run is, as passed to RunOptions::on_progress.
struct Progress {
    double fraction = 0.0;  ///< 0 to 1; never decreases within a run
    std::string stage{};      ///< what the run is doing ("polygonising", "tracing", ...)
};

/// @brief Options of Model::run(). The defaults are the command line's.
///
/// The callbacks are called one at a time, from the thread that runs the
/// manager: the caller's thread, or a thread of the arena when the caller
/// cannot join it.
struct RunOptions {
    /// Worker threads: 0 runs in the calling thread's task arena (all cores
    /// unless the caller limits them); N > 0 runs in an arena of N threads
    /// made for the run. Ignored when `arena` is given.
    int threads = 0;
    /// The caller's own arena to run in, or null. The run uses only that
    /// arena's threads, so that a host can share its thread pool.
    tbb::task_arena* arena = nullptr;
    std::uint64_t seed = 1;  ///< the run's random seed; the lines depend on it
    int resolution = 20;     ///< blackboard voxels along the model's longest axis, 1–1024
    int lod = 5;             ///< level of detail 1–10: the tracing step is 2.5 voxels / lod
    /// The view for silhouettes and hidden-line removal; none: the model's.
    std::optional<Camera> camera{};
    /// Budget: field evaluations (0: none). Over it the run stops at its next
    /// check and returns what it traced, marked partial ("max_evals").
    std::uint64_t max_evals = 0;
    /// Budget: wall-clock seconds (0: none), as max_evals ("time_limit").
    double time_limit = 0.0;
    /// Set by the host (another thread, a signal handler) to stop the run
    /// gracefully, as max_evals ("stopped"). May be null.
    const std::atomic<bool>* stop = nullptr;
    /// Called from the run's thread as the run goes; returning false stops
    /// the run as `stop` does. Once either callback has returned false,
    /// neither is called again in that run.
    std::function<bool(const Progress&)> on_progress{};
    /// Called from the run's thread for every traced line as it is committed
    /// (before line ends are linked and before hidden-line removal, so every
    /// point is marked visible); returning false stops the run as `stop`
    /// does. The line's id counts the events from 0.
    std::function<bool(const Line&)> on_line{};

    /// The behaviours the run may schedule, by name (behaviour.hpp); null:
    /// the built-in ones. The registry must outlive the run.
    const Behaviours* behaviours = nullptr;
    /// The host's own tasks: behaviours of the registry started at seeds,
    /// scheduled with the run's others by their behaviour's rank.
    std::vector<BehaviourTask> tasks{};
    /// Find the rough features and trace them, then explore the surface,
    /// following every feature point the smarticles identify (the automatic
    /// run); false: run only `tasks`.
    bool automatic = true;
    /// What the run lays on the surface once the outlines are traced:
    /// strokes, stipples and colour accents (Result::strokes,
    /// Result::shading); null: the outlines only. Must outlive the run.
    const Style* style = nullptr;
};

}  // namespace smarticles
