// Conversions between the public value types and the modules' own.

#include "api/detail.hpp"

namespace smarticles {

std::string_view to_string(LineKind kind) { return blackboard::to_string(api::to_internal(kind)); }
std::string_view to_string(Stage stage) { return blackboard::to_string(api::to_internal(stage)); }
std::string_view to_string(StrokeStyle style) { return blackboard::to_string(static_cast<blackboard::StrokeStyle>(style)); }
std::string_view to_string(StrokeDirection direction) {
    return blackboard::to_string(static_cast<blackboard::StrokeDirection>(direction));
}

std::size_t Result::count(LineKind kind, Stage stage) const {
    std::size_t n = 0;
    for (const Line& l : lines) n += l.kind == kind && l.stage == stage;
    return n;
}

namespace api {

glm::dvec3 to_glm(const Vec3& v) { return {v.x, v.y, v.z}; }
Vec3 to_vec3(const glm::dvec3& v) { return {v.x, v.y, v.z}; }

Camera to_public(const field::Camera& c) {
    return Camera{to_vec3(c.eye), to_vec3(c.target), to_vec3(c.up), c.fov_deg, c.width, c.height,
                  c.orthographic, c.ortho_height};
}

field::Camera to_field(const Camera& c) {
    field::Camera f;
    f.eye = to_glm(c.eye);
    f.target = to_glm(c.target);
    f.up = to_glm(c.up);
    f.fov_deg = c.fov_deg;
    f.width = c.width;
    f.height = c.height;
    f.orthographic = c.orthographic;
    f.ortho_height = c.ortho_height;
    return f;
}

LineKind to_public(blackboard::FeatureKind k) {
    switch (k) {
    case blackboard::FeatureKind::silhouette: return LineKind::silhouette;
    case blackboard::FeatureKind::crease: return LineKind::crease;
    case blackboard::FeatureKind::curvature: return LineKind::curvature;
    case blackboard::FeatureKind::user: return LineKind::user;
    }
    return LineKind::user;
}
Stage to_public(blackboard::Stage s) { return s == blackboard::Stage::rough ? Stage::rough : Stage::traced; }

blackboard::FeatureKind to_internal(LineKind k) {
    switch (k) {
    case LineKind::silhouette: return blackboard::FeatureKind::silhouette;
    case LineKind::crease: return blackboard::FeatureKind::crease;
    case LineKind::curvature: return blackboard::FeatureKind::curvature;
    case LineKind::user: return blackboard::FeatureKind::user;
    }
    return blackboard::FeatureKind::user;
}
blackboard::Stage to_internal(Stage s) { return s == Stage::rough ? blackboard::Stage::rough : blackboard::Stage::traced; }

// The public stroke enums list the same values in the same order.
static_assert(static_cast<int>(StrokeStyle::curved) == static_cast<int>(blackboard::StrokeStyle::curved));
static_assert(static_cast<int>(StrokeDirection::centroid) == static_cast<int>(blackboard::StrokeDirection::centroid));

Stroke to_public(const blackboard::Stroke& s) {
    Stroke out;
    out.id = s.id;
    out.style = static_cast<StrokeStyle>(s.style);
    out.direction = static_cast<StrokeDirection>(s.direction);
    out.points.reserve(s.points.size());
    for (std::size_t i = 0; i < s.points.size(); ++i)
        out.points.push_back({to_vec3(s.points[i]), i < s.visible.size() ? static_cast<bool>(s.visible[i]) : true});
    for (const glm::dvec3& n : s.normals) out.normals.push_back(to_vec3(n));
    out.curvature = s.curvature;
    out.light = s.light;
    return out;
}

blackboard::Stroke to_internal(const Stroke& s) {
    blackboard::Stroke out;
    out.id = static_cast<std::uint32_t>(s.id);
    out.style = static_cast<blackboard::StrokeStyle>(s.style);
    out.direction = static_cast<blackboard::StrokeDirection>(s.direction);
    for (const LinePoint& p : s.points) {
        out.points.push_back(to_glm(p.position));
        out.visible.push_back(p.visible);
    }
    for (const Vec3& n : s.normals) out.normals.push_back(to_glm(n));
    out.normals.resize(out.points.size(), glm::dvec3(0.0));
    out.curvature = s.curvature;
    out.light = s.light;
    return out;
}

ShadedTriangle to_public(const blackboard::ShadedTriangle& t) {
    ShadedTriangle out;
    for (int i = 0; i < 3; ++i) {
        out.corners[i] = to_vec3(t.corners[i]);
        out.colours[i] = to_vec3(t.colours[i]);
        out.weights[i] = t.weights[i];
    }
    return out;
}

blackboard::ShadedTriangle to_internal(const ShadedTriangle& t) {
    blackboard::ShadedTriangle out;
    for (int i = 0; i < 3; ++i) {
        out.corners[i] = to_glm(t.corners[i]);
        out.colours[i] = to_glm(t.colours[i]);
        out.weights[i] = t.weights[i];
    }
    return out;
}

Line to_public(const blackboard::FeatureLine& line, const std::vector<bool>* visible, std::size_t id) {
    Line out;
    out.id = id;
    out.kind = to_public(line.kind);
    out.stage = to_public(line.stage);
    out.closed = line.closed;
    out.points.reserve(line.points.size());
    for (std::size_t i = 0; i < line.points.size(); ++i)
        out.points.push_back({to_vec3(line.points[i]), visible == nullptr || (i < visible->size() && (*visible)[i])});
    return out;
}

engine::RunResult to_engine(const Result& r) {
    engine::RunResult out;
    out.lines.reserve(r.lines.size());
    for (const Line& l : r.lines) {
        engine::OutputLine o;
        o.line.kind = to_internal(l.kind);
        o.line.stage = to_internal(l.stage);
        o.line.closed = l.closed;
        o.line.points.reserve(l.points.size());
        o.visible.reserve(l.points.size());
        for (const LinePoint& p : l.points) {
            o.line.points.push_back(to_glm(p.position));
            o.visible.push_back(p.visible);
        }
        out.lines.push_back(std::move(o));
    }
    for (const Stroke& k : r.strokes) out.strokes.push_back(to_internal(k));
    for (const ShadedTriangle& t : r.shading) out.shading.push_back(to_internal(t));
    const Stats& s = r.stats;
    out.stats.field_evals = s.field_evals;
    out.stats.wall_seconds = s.wall_seconds;
    out.stats.threads = s.threads;
    out.stats.seed = s.seed;
    out.stats.smarticles = s.smarticles;
    out.stats.steps = s.steps;
    out.stats.voxels = s.voxels;
    out.stats.tasks = s.tasks;
    out.stats.iterations = s.iterations;
    out.stats.points_traced = s.points_traced;
    out.stats.points_kept = s.points_kept;
    for (std::size_t i = 0; i < s.stages.size(); ++i) out.stats.stages[i] = {s.stages[i].field_evals, s.stages[i].seconds};
    out.partial = r.partial;
    out.stop_reason = r.stop_reason;
    return out;
}

field::Model writer_model(const Result& r) {
    field::Model m;
    m.name = r.model;
    m.camera = to_field(r.camera);
    return m;
}

}  // namespace api
}  // namespace smarticles
