// Model::run(): the public options mapped onto the engine's, the run put in
// the arena asked for, and the engine's result turned into public values.

#include "api/detail.hpp"

#include <tbb/task_arena.h>

#include <cmath>
#include <string>

namespace smarticles {

namespace {

[[noreturn]] void bad_option(const std::string& what) { throw Error(Error::Kind::options, what); }

void check(const RunOptions& o) {
    if (o.threads < 0) bad_option("threads: expected 0 (the caller's arena) or a positive number, got " + std::to_string(o.threads));
    if (o.resolution < 1 || o.resolution > 1024)
        bad_option("resolution: expected an integer in [1, 1024], got " + std::to_string(o.resolution));
    if (o.lod < 1 || o.lod > 10) bad_option("lod: expected an integer in [1, 10], got " + std::to_string(o.lod));
    if (!std::isfinite(o.time_limit) || o.time_limit < 0.0)
        bad_option("time_limit: expected 0 (none) or a positive number of seconds, got " + std::to_string(o.time_limit));
}

// The host's tasks against the registry: a name it holds, of a path
// behaviour (not a polygon-processing role), at a finite seed.
std::vector<engine::UserTask> checked_tasks(const RunOptions& o, const agents::BehaviourRegistry& registry) {
    std::vector<engine::UserTask> out;
    for (std::size_t i = 0; i < o.tasks.size(); ++i) {
        const BehaviourTask& t = o.tasks[i];
        const std::string at = "tasks[" + std::to_string(i) + "]";
        const agents::BehaviourInfo* b = registry.find(t.behaviour);
        if (b == nullptr || !b->make)
            throw Error(Error::Kind::options,
                        "expected the name of a registered path behaviour, got \"" + t.behaviour + "\"" +
                            (b ? " (a polygon-processing role)" : ""),
                        at + ".behaviour", {}, "the name of a registered path behaviour", "\"" + t.behaviour + "\"");
        if (!std::isfinite(t.seed.x) || !std::isfinite(t.seed.y) || !std::isfinite(t.seed.z))
            throw Error(Error::Kind::options, "expected a point of finite coordinates", at + ".seed", {},
                        "a point of finite coordinates");
        out.push_back({t.behaviour, api::to_glm(t.seed)});
    }
    return out;
}

// A camera checked by the loader's own rules: a model document with a unit
// sphere and the camera, so that messages name "camera.fov_deg" and so on.
field::Camera checked_camera(const Camera& c) {
    ModelSpec probe;
    probe.camera = c;
    try {
        return Model::build(probe).impl().model.camera;
    } catch (const Error& e) {
        throw Error(Error::Kind::options, e.message(), e.json_path(), {}, e.expected(), e.got());
    }
}

}  // namespace

Result Model::run(const RunOptions& o) const {
    check(o);
    const field::Model* model = &impl_->model;
    field::Model viewed;
    if (o.camera) {
        viewed = impl_->model;
        viewed.camera = checked_camera(*o.camera);
        viewed.camera_given = true;
        model = &viewed;
    }

    engine::EngineOptions eo;
    eo.resolution = o.resolution;
    eo.lod = o.lod;
    eo.seed = o.seed;
    eo.max_evals = o.max_evals;
    eo.time_limit = o.time_limit;
    eo.stop = o.stop;
    const agents::BehaviourRegistry& registry =
        o.behaviours != nullptr ? api::registry(*o.behaviours) : agents::builtin_behaviours();
    eo.behaviours = &registry;
    eo.tasks = checked_tasks(o, registry);
    eo.automatic = o.automatic;
    if (o.style != nullptr) eo.illustration = o.style->impl().style.illustration;
    // Once a callback has asked to stop, neither is called again: the run
    // only finishes the batch it is committing and removes hidden lines.
    bool stopped = false;
    if (o.on_progress)
        eo.progress = [&o, &stopped](double fraction, const std::string& stage) {
            if (stopped) return false;
            stopped = !o.on_progress(Progress{fraction, stage});
            return !stopped;
        };
    std::size_t events = 0;
    if (o.on_line)
        eo.on_line = [&o, &events, &stopped](const blackboard::FeatureLine& line) {
            if (stopped) return false;
            stopped = !o.on_line(api::to_public(line, nullptr, events++));
            return !stopped;
        };

    engine::RunResult r;
    auto go = [&] { r = engine::run(*model, *impl_->field, eo); };
    try {
        if (o.arena != nullptr) {
            o.arena->execute(go);
        } else if (o.threads > 0) {
            tbb::task_arena arena(o.threads);
            arena.execute(go);
        } else {
            go();
        }
    } catch (const std::invalid_argument& e) {
        throw Error(Error::Kind::options, e.what());
    }

    Result out;
    out.model = model->name;
    out.camera = api::to_public(model->camera);
    out.lines.reserve(r.lines.size());
    for (std::size_t i = 0; i < r.lines.size(); ++i) out.lines.push_back(api::to_public(r.lines[i].line, &r.lines[i].visible, i));
    out.strokes.reserve(r.strokes.size());
    for (const blackboard::Stroke& k : r.strokes) out.strokes.push_back(api::to_public(k));
    out.shading.reserve(r.shading.size());
    for (const blackboard::ShadedTriangle& t : r.shading) out.shading.push_back(api::to_public(t));
    const engine::RunStats& s = r.stats;
    out.stats = Stats{s.field_evals, s.wall_seconds, s.threads,  s.seed,          s.smarticles, s.steps,
                      s.voxels,      s.tasks,        s.iterations, s.points_traced, s.points_kept, {}};
    static_assert(engine::kRunStages == kStageNames.size());
    for (std::size_t i = 0; i < engine::kRunStages; ++i) out.stats.stages[i] = {s.stages[i].field_evals, s.stages[i].seconds};
    out.partial = r.partial;
    out.stop_reason = r.stop_reason;
    return out;
}

}  // namespace smarticles
