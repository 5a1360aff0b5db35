// Models from JSON text, files and code. A tree built in code is written as
// a model document and read by the same loader as a file, so that the rules
// and their messages (with JSON paths) are the same.

#include "api/detail.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>

namespace smarticles {

using nlohmann::ordered_json;

namespace {

double finite(double v, const std::string& path) {
    if (!std::isfinite(v)) {
        const char* got = std::isnan(v) ? "nan" : v > 0 ? "inf" : "-inf";
        throw Error(Error::Kind::model, std::string("expected a finite number, got ") + got, path, {}, "a finite number",
                    got);
    }
    return v;
}

ordered_json vec(const Vec3& v, const std::string& path) {
    return ordered_json::array({finite(v.x, path + "[0]"), finite(v.y, path + "[1]"), finite(v.z, path + "[2]")});
}

const char* axis_name(Axis a) { return a == Axis::x ? "x" : a == Axis::y ? "y" : "z"; }

// Depth is checked before descending, so that the recursion is bounded by
// the depth limit.
ordered_json node_json(const Node& node, const std::string& path, std::size_t depth, const LoadLimits& limits) {
    if (depth > limits.max_depth)
        throw Error(Error::Kind::model,
                    "nesting deeper than " + std::to_string(limits.max_depth) + " levels (the depth limit)", path);
    const Node::Data& d = node.data();
    ordered_json j;
    const bool primitive = d.kind <= NodeKind::rect;
    j[primitive ? "prim" : "op"] = to_string(d.kind);
    if (!d.attr.empty()) j["attr"] = d.attr;
    auto key = [&](const char* k) { return path + "." + k; };
    switch (d.kind) {
    case NodeKind::point: j["center"] = vec(d.v0, key("center")); break;
    case NodeKind::line:
        j["a"] = vec(d.v0, key("a"));
        j["b"] = vec(d.v1, key("b"));
        break;
    case NodeKind::circle:
    case NodeKind::disc:
        j["center"] = vec(d.v0, key("center"));
        j["normal"] = vec(d.v1, key("normal"));
        {
            const char* size_key = d.kind == NodeKind::circle ? "ring" : "disc_radius";
            j[size_key] = finite(d.size, key(size_key));
        }
        break;
    case NodeKind::rect:
        j["center"] = vec(d.v0, key("center"));
        j["u"] = vec(d.v1, key("u"));
        j["v"] = vec(d.v2, key("v"));
        break;
    case NodeKind::ricci: j["n"] = finite(d.ricci_n, key("n")); break;
    case NodeKind::transform:
        j["translate"] = vec(d.transform.translate, key("translate"));
        j["rotate_deg"] = vec(d.transform.rotate_deg, key("rotate_deg"));
        j["scale"] = finite(d.transform.scale, key("scale"));
        break;
    case NodeKind::twist:
    case NodeKind::taper:
    case NodeKind::bend:
        j["axis"] = axis_name(d.axis);
        j["rate"] = finite(d.rate, key("rate"));
        break;
    default: break;
    }
    if (primitive) {
        j["radius"] = finite(d.radius, key("radius"));
        if (d.weight) j["weight"] = finite(*d.weight, key("weight"));
    } else if (d.weight) {
        throw Error(Error::Kind::model, "only primitives take a weight", key("weight"));
    }
    if (d.kind >= NodeKind::transform) {
        j["child"] = node_json(d.children.at(0), key("child"), depth + 1, limits);
    } else if (!primitive) {
        ordered_json children = ordered_json::array();
        for (std::size_t i = 0; i < d.children.size(); ++i)
            children.push_back(node_json(d.children[i], key("children") + "[" + std::to_string(i) + "]", depth + 1, limits));
        j["children"] = std::move(children);
    }
    return j;
}

ordered_json camera_json(const Camera& c) {
    ordered_json j;
    j["eye"] = vec(c.eye, "camera.eye");
    j["target"] = vec(c.target, "camera.target");
    j["up"] = vec(c.up, "camera.up");
    j["fov_deg"] = finite(c.fov_deg, "camera.fov_deg");
    j["width"] = c.width;
    j["height"] = c.height;
    j["orthographic"] = c.orthographic;
    j["ortho_height"] = finite(c.ortho_height, "camera.ortho_height");
    return j;
}

ordered_json spec_json(const ModelSpec& spec, const LoadLimits& limits) {
    ordered_json doc;
    doc["name"] = spec.name;
    doc["iso"] = finite(spec.iso, "iso");
    doc["root"] = node_json(spec.root, "root", 1, limits);
    if (spec.camera) doc["camera"] = camera_json(*spec.camera);
    if (!spec.lights.empty()) {
        ordered_json lights = ordered_json::array();
        for (std::size_t i = 0; i < spec.lights.size(); ++i)
            lights.push_back({{"position", vec(spec.lights[i].position, "lights[" + std::to_string(i) + "].position")}});
        doc["lights"] = std::move(lights);
    }
    return doc;
}

Model make(field::LoadResult loaded, const std::string& file) {
    auto impl = std::make_shared<Model::Impl>();
    impl->model = std::move(loaded.model);
    impl->warnings = std::move(loaded.warnings);
    try {
        impl->field = std::make_unique<const field::Field>(impl->model);
    } catch (const std::invalid_argument& e) {
        throw Error(Error::Kind::model, e.what(), "root", file);
    }
    if (impl->field->bounds().empty())
        throw Error(Error::Kind::model, "the model has no surface (its field is never positive)", "root", file);
    return Model::Impl::wrap(std::move(impl));
}

field::LoadLimits field_limits(const LoadLimits& l) { return {l.max_depth, l.max_nodes, l.max_file_bytes}; }

}  // namespace

Model Model::Impl::wrap(std::shared_ptr<const Impl> impl) { return Model(std::move(impl)); }

std::string to_json(const ModelSpec& spec) {
    LoadLimits unlimited;
    unlimited.max_depth = static_cast<std::size_t>(-1);
    return spec_json(spec, unlimited).dump(2) + "\n";
}

Model Model::parse(std::string_view json_text, const LoadLimits& limits, std::string default_name) {
    field::LoadResult loaded;
    try {
        loaded = field::parse_model(json_text, field_limits(limits), std::move(default_name));
    } catch (const field::ModelError& e) {
        throw api::model_error(e);
    }
    return make(std::move(loaded), {});
}

Model Model::load(const std::string& path, const LoadLimits& limits) {
    field::LoadResult loaded;
    try {
        loaded = field::load_model_file(path, field_limits(limits));
    } catch (const field::ModelError& e) {
        throw api::model_error(e, path);
    }
    return make(std::move(loaded), path);
}

Model Model::build(const ModelSpec& spec, const LoadLimits& limits) {
    return parse(spec_json(spec, limits).dump(), limits, spec.name);
}

const std::string& Model::name() const { return impl_->model.name; }
double Model::iso() const { return impl_->model.iso; }
Camera Model::camera() const { return api::to_public(impl_->model.camera); }
bool Model::camera_given() const { return impl_->model.camera_given; }
std::vector<Light> Model::lights() const {
    std::vector<Light> out;
    for (const field::Light& l : impl_->model.lights) out.push_back(Light{api::to_vec3(l.position)});
    return out;
}
Box Model::bounds() const {
    const field::Box& b = impl_->field->bounds();
    return Box{api::to_vec3(b.lo), api::to_vec3(b.hi)};
}
std::size_t Model::node_count() const { return impl_->model.tree.nodes.size(); }
std::size_t Model::primitive_count() const { return impl_->model.tree.primitive_count(); }
std::size_t Model::depth() const { return impl_->model.tree.depth(); }
std::vector<std::string> Model::labels() const { return impl_->model.tree.labels(); }
const std::vector<std::string>& Model::warnings() const { return impl_->warnings; }

}  // namespace smarticles
