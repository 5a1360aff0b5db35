#include "render/drawing.hpp"

#include <cmath>

namespace smarticles::render {

Projection::Projection(const field::Camera& camera) : cam_(camera) {
    forward_ = glm::normalize(camera.target - camera.eye);
    right_ = glm::normalize(glm::cross(forward_, camera.up));
    up_ = glm::cross(right_, forward_);
    focal_ = 0.5 * camera.height / std::tan(0.5 * glm::radians(camera.fov_deg));
}

std::optional<glm::dvec2> Projection::project(const glm::dvec3& p) const {
    const glm::dvec3 d = p - cam_.eye;
    const double x = glm::dot(d, right_), y = glm::dot(d, up_), z = glm::dot(d, forward_);
    if (cam_.orthographic) {
        const double s = cam_.height / cam_.ortho_height;
        return glm::dvec2(0.5 * cam_.width + s * x, 0.5 * cam_.height - s * y);
    }
    if (z <= 1e-9) return std::nullopt;
    return glm::dvec2(0.5 * cam_.width + focal_ * x / z, 0.5 * cam_.height - focal_ * y / z);
}

namespace {

std::size_t layer_of(blackboard::FeatureKind k) {
    switch (k) {
    case blackboard::FeatureKind::curvature: return 2;
    case blackboard::FeatureKind::crease: return 3;
    case blackboard::FeatureKind::silhouette: return 4;
    default: return 4;
    }
}

}  // namespace

Drawing make_drawing(const field::Camera& camera, const std::vector<LineInput>& lines, const DrawingOptions& o) {
    Drawing d;
    d.width = camera.width;
    d.height = camera.height;
    const double scale = camera.height / 800.0;  // widths are for an 800-pixel image
    d.layers = {
        {"hidden", {0.8 * scale, "#808080", true}, {}},
        {"rough", {0.8 * scale, "#c04040", false}, {}},
        {"curvature", {1.2 * scale, "#303030", false}, {}},
        {"creases", {2.0 * scale, "#000000", false}, {}},
        {"silhouettes", {2.6 * scale, "#000000", false}, {}},
    };
    const Projection proj(camera);
    for (const LineInput& in : lines) {
        const blackboard::FeatureLine& l = *in.line;
        const bool rough = l.stage == blackboard::Stage::rough;
        if (rough && !o.rough) continue;
        const std::size_t n = l.points.size();
        if (n < 2) continue;
        // Runs of equal visibility; a closed line wraps around.
        const std::size_t segments = l.closed ? n : n - 1;
        std::vector<glm::dvec2> run;
        int run_layer = -1;
        auto flush = [&] {
            if (run.size() >= 2 && run_layer >= 0) d.layers[static_cast<std::size_t>(run_layer)].polylines.push_back(run);
            run.clear();
        };
        for (std::size_t s = 0; s < segments; ++s) {
            const std::size_t a = s, b = (s + 1) % n;
            const bool visible = (*in.visible)[a] && (*in.visible)[b];
            int layer = rough ? 1 : visible ? static_cast<int>(layer_of(l.kind)) : (o.hidden ? 0 : -1);
            if (rough && !visible && !o.hidden) layer = -1;
            const auto pa = proj.project(l.points[a]), pb = proj.project(l.points[b]);
            if (!pa || !pb) layer = -1;
            if (layer != run_layer) {
                flush();
                run_layer = layer;
            }
            if (layer < 0) continue;
            if (run.empty()) run.push_back(*pa);
            run.push_back(*pb);
        }
        flush();
    }
    std::vector<Layer> kept;
    for (Layer& layer : d.layers)
        if ((layer.id != "hidden" || o.hidden) && (layer.id != "rough" || o.rough)) kept.push_back(std::move(layer));
    d.layers = std::move(kept);
    return d;
}

}  // namespace smarticles::render
