#include "engine/features_json.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <stdexcept>

namespace smarticles::engine {

using nlohmann::ordered_json;

namespace {
ordered_json vec(const glm::dvec3& v) { return ordered_json::array({v.x, v.y, v.z}); }
}  // namespace

std::string features_json(const field::Model& model, const RunResult& result) {
    ordered_json doc;
    doc["format"] = "smarticles-features/1";
    doc["model"] = model.name;
    doc["partial"] = result.partial;
    const field::Camera& c = model.camera;
    ordered_json cam;
    cam["eye"] = vec(c.eye);
    cam["target"] = vec(c.target);
    cam["up"] = vec(c.up);
    cam["fov_deg"] = c.fov_deg;
    cam["width"] = c.width;
    cam["height"] = c.height;
    if (c.orthographic) {
        cam["orthographic"] = true;
        cam["ortho_height"] = c.ortho_height;
    }
    doc["camera"] = cam;
    ordered_json lines = ordered_json::array();
    for (std::size_t i = 0; i < result.lines.size(); ++i) {
        const auto& l = result.lines[i];
        ordered_json j;
        j["id"] = i;
        j["kind"] = std::string(blackboard::to_string(l.line.kind));
        j["stage"] = std::string(blackboard::to_string(l.line.stage));
        j["closed"] = l.line.closed;
        ordered_json pts = ordered_json::array();
        for (const auto& p : l.line.points) pts.push_back(vec(p));
        j["points"] = std::move(pts);
        ordered_json vis = ordered_json::array();
        for (bool v : l.visible) vis.push_back(v);
        j["visible"] = std::move(vis);
        lines.push_back(std::move(j));
    }
    doc["lines"] = std::move(lines);
    ordered_json strokes = ordered_json::array();
    for (const blackboard::Stroke& k : result.strokes) {
        ordered_json j;
        j["id"] = k.id;
        j["style"] = std::string(blackboard::to_string(k.style));
        j["direction"] = std::string(blackboard::to_string(k.direction));
        ordered_json pts = ordered_json::array();
        for (const auto& p : k.points) pts.push_back(vec(p));
        j["points"] = std::move(pts);
        ordered_json vis = ordered_json::array();
        for (bool v : k.visible) vis.push_back(v);
        j["visible"] = std::move(vis);
        strokes.push_back(std::move(j));
    }
    doc["strokes"] = std::move(strokes);
    const RunStats& s = result.stats;
    ordered_json st;
    st["field_evals"] = s.field_evals;
    st["wall_seconds"] = s.wall_seconds;
    st["threads"] = s.threads;
    st["seed"] = s.seed;
    st["smarticles"] = s.smarticles;
    st["steps"] = s.steps;
    st["voxels"] = s.voxels;
    st["points_traced"] = s.points_traced;
    st["points_kept"] = s.points_kept;
    ordered_json stages;
    for (std::size_t i = 0; i < kRunStages; ++i)
        stages[std::string(to_string(static_cast<RunStage>(i)))] = {{"field_evals", s.stages[i].field_evals},
                                                                    {"seconds", s.stages[i].seconds}};
    st["stages"] = std::move(stages);
    doc["stats"] = st;
    return doc.dump(2) + "\n";
}

void write_features_json(std::ostream& out, const field::Model& model, const RunResult& result) {
    const std::string text = features_json(model, result);
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) throw std::runtime_error("writing features.json failed");
}

void write_features_json(const std::string& path, const field::Model& model, const RunResult& result) {
    const std::string text = features_json(model, result);
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(path + ": cannot open for writing");
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.close();  // the last buffer is written here: check it too
    if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace smarticles::engine
