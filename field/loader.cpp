#include "field/loader.hpp"

#include "field/detail/primitive_kernel.hpp"
#include "field/detail/warp_map.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>

namespace smarticles::field {

using nlohmann::json;

namespace {

// JSON nesting allowed per BlobTree level: the node object and its
// "children" array.
constexpr std::size_t kJsonLevelsPerNode = 2;
constexpr std::size_t kJsonSlack = 8;
constexpr std::size_t kMaxLights = 64;
constexpr int kMaxImageSide = 16384;
// Lengths (radii, coordinates) outside this range lose the kernel to
// underflow or the float BVH to rounding: refused with a clear message.
constexpr double kMinLength = 1e-6;
constexpr double kMaxLength = 1e6;

struct TooDeep {};

std::string describe(const json& j) {
    if (j.is_number_float()) {
        const double v = j.get<double>();
        if (std::isnan(v)) return "nan";
        if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    }
    std::string s = j.dump();
    if (s.size() > 48) s = s.substr(0, 45) + "...";
    return s;
}

// Long paths (deep trees) are cut in the middle so that messages stay one line.
std::string short_path(const std::string& path) {
    if (path.size() <= 160) return path;
    return path.substr(0, 60) + "..." + path.substr(path.size() - 90);
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
    throw ModelError(short_path(path) + ": " + what);
}

[[noreturn]] void expected(const std::string& path, const std::string& what, const json& got) {
    fail(path, "expected " + what + ", got " + describe(got));
}

std::string join(std::initializer_list<const char*> names) {
    std::string s;
    for (const char* n : names) {
        if (!s.empty()) s += ", ";
        s += n;
    }
    return s;
}

class Reader {
public:
    Reader(const LoadLimits& limits, std::vector<std::string>& warnings)
        : limits_(limits), warnings_(warnings) {}

    // Warns about keys of `obj` not in `known`.
    void check_keys(const json& obj, const std::string& path, std::initializer_list<const char*> known) {
        for (auto it = obj.begin(); it != obj.end(); ++it) {
            bool ok = false;
            for (const char* k : known) ok = ok || it.key() == k;
            if (!ok) warnings_.push_back(short_path(path + "." + it.key()) + ": unknown key, ignored");
        }
    }

    static const json& require(const json& obj, const std::string& path, const char* key, const char* what) {
        auto it = obj.find(key);
        if (it == obj.end()) fail(path, std::string("missing key \"") + key + "\" (expected " + what + ")");
        return *it;
    }

    static double number(const json& j, const std::string& path) {
        if (!j.is_number()) expected(path, "a number", j);
        const double v = j.get<double>();
        if (!std::isfinite(v)) expected(path, "a finite number", j);
        return v;
    }
    static double positive(const json& j, const std::string& path) {
        if (!j.is_number() || !std::isfinite(j.get<double>()) || j.get<double>() <= 0.0)
            expected(path, "a positive number", j);
        return j.get<double>();
    }
    // A positive length within [kMinLength, kMaxLength].
    static double length(const json& j, const std::string& path) {
        const double v = positive(j, path);
        if (v < kMinLength || v > kMaxLength) expected(path, "a length between 1e-06 and 1e+06", j);
        return v;
    }
    static glm::dvec3 vec3(const json& j, const std::string& path) {
        if (!j.is_array() || j.size() != 3) expected(path, "an array of 3 numbers", j);
        glm::dvec3 v;
        for (int i = 0; i < 3; ++i) {
            if (!j[i].is_number()) expected(path, "an array of 3 numbers", j);
            v[i] = j[i].get<double>();
            if (!std::isfinite(v[i]) || std::abs(v[i]) > kMaxLength)
                expected(path + "[" + std::to_string(i) + "]", "a finite number within +-1e+06", j[i]);
        }
        return v;
    }
    static glm::dvec3 nonzero_vec3(const json& j, const std::string& path) {
        const glm::dvec3 v = vec3(j, path);
        if (glm::dot(v, v) <= 1e-24) expected(path, "a non-zero vector", j);
        return v;
    }
    static double opt_number(const json& obj, const std::string& path, const char* key, double dflt) {
        auto it = obj.find(key);
        return it == obj.end() ? dflt : number(*it, path + "." + key);
    }

    std::uint32_t read_node(const json& j, const std::string& path, std::size_t depth, BlobTree& tree) {
        if (depth > limits_.max_depth)
            fail(path, "nesting deeper than " + std::to_string(limits_.max_depth) + " levels (the depth limit)");
        if (!j.is_object()) expected(path, "a node object with \"prim\" or \"op\"", j);
        const bool has_prim = j.contains("prim"), has_op = j.contains("op");
        if (has_prim && has_op) fail(path, "expected either \"prim\" or \"op\", not both");
        if (!has_prim && !has_op) fail(path, "expected a node with \"prim\" or \"op\"");

        Node node;
        node.path = short_path(path);
        if (auto it = j.find("attr"); it != j.end()) {
            if (!it->is_string()) expected(path + ".attr", "a string", *it);
            node.attr = it->get<std::string>();
        }
        if (has_prim) {
            read_primitive(j, path, node);
        } else {
            const json& op = j["op"];
            if (!op.is_string()) expected(path + ".op", "a string", op);
            const std::string name = op.get<std::string>();
            static const std::pair<const char*, NodeKind> kOps[] = {
                {"blend", NodeKind::blend},         {"union", NodeKind::union_},
                {"intersection", NodeKind::intersection}, {"difference", NodeKind::difference},
                {"ricci", NodeKind::ricci},         {"transform", NodeKind::transform},
                {"twist", NodeKind::twist},         {"taper", NodeKind::taper},
                {"bend", NodeKind::bend}};
            bool found = false;
            for (auto& [n, k] : kOps)
                if (name == n) { node.kind = k; found = true; }
            if (!found)
                expected(path + ".op",
                         "one of " + join({"blend", "union", "intersection", "difference", "ricci", "transform",
                                           "twist", "taper", "bend"}),
                         op);
            if (is_operator(node.kind)) read_operator(j, path, depth, node, tree);
            else read_warp(j, path, depth, node, tree);
        }
        if (tree.nodes.size() >= limits_.max_nodes)
            fail(path, "more than " + std::to_string(limits_.max_nodes) + " nodes (the node limit)");
        support_.push_back(support_of(node));
        tree.nodes.push_back(std::move(node));
        return static_cast<std::uint32_t>(tree.nodes.size() - 1);
    }

private:
    void read_primitive(const json& j, const std::string& path, Node& node) {
        const json& prim = j["prim"];
        if (!prim.is_string()) expected(path + ".prim", "a string", prim);
        const std::string name = prim.get<std::string>();
        PrimitiveParams& p = node.prim;
        auto field = [&](const char* key) { return path + "." + key; };
        auto common = [&] {
            p.radius = length(require(j, path, "radius", "a positive number"), field("radius"));
            if (auto it = j.find("weight"); it != j.end()) {
                p.weight = number(*it, field("weight"));
                if (p.weight == 0.0) expected(field("weight"), "a finite non-zero number", *it);
            }
        };
        if (name == "point") {
            node.kind = NodeKind::point;
            check_keys(j, path, {"prim", "attr", "radius", "weight", "center"});
            p.p0 = vec3(require(j, path, "center", "an array of 3 numbers"), field("center"));
        } else if (name == "line") {
            node.kind = NodeKind::line;
            check_keys(j, path, {"prim", "attr", "radius", "weight", "a", "b"});
            p.p0 = vec3(require(j, path, "a", "an array of 3 numbers"), field("a"));
            p.p1 = vec3(require(j, path, "b", "an array of 3 numbers"), field("b"));
        } else if (name == "circle" || name == "disc") {
            const bool circle = name == "circle";
            node.kind = circle ? NodeKind::circle : NodeKind::disc;
            const char* size_key = circle ? "ring" : "disc_radius";
            check_keys(j, path, {"prim", "attr", "radius", "weight", "center", "normal", size_key});
            p.p0 = vec3(require(j, path, "center", "an array of 3 numbers"), field("center"));
            p.p1 = glm::normalize(nonzero_vec3(require(j, path, "normal", "a non-zero vector"), field("normal")));
            p.size = length(require(j, path, size_key, "a positive number"), field(size_key));
        } else if (name == "rect") {
            node.kind = NodeKind::rect;
            check_keys(j, path, {"prim", "attr", "radius", "weight", "center", "u", "v"});
            p.p0 = vec3(require(j, path, "center", "an array of 3 numbers"), field("center"));
            p.p1 = nonzero_vec3(require(j, path, "u", "a non-zero vector"), field("u"));
            p.p2 = nonzero_vec3(require(j, path, "v", "a non-zero vector"), field("v"));
            const double c = glm::length(glm::cross(p.p1, p.p2));
            if (c <= 1e-9 * glm::length(p.p1) * glm::length(p.p2))
                expected(field("v"), "a vector not parallel to u", j["v"]);
        } else {
            expected(path + ".prim", "one of " + join({"point", "line", "circle", "disc", "rect"}), prim);
        }
        common();
    }

    void read_children(const json& j, const std::string& path, std::size_t depth, Node& node, BlobTree& tree) {
        const json& ch = require(j, path, "children", "a non-empty array of nodes");
        const std::string cpath = path + ".children";
        if (!ch.is_array() || ch.empty()) expected(cpath, "a non-empty array of nodes", ch);
        if (ch.size() > limits_.max_nodes)
            fail(cpath, "more than " + std::to_string(limits_.max_nodes) + " nodes (the node limit)");
        node.children.reserve(ch.size());
        for (std::size_t i = 0; i < ch.size(); ++i)
            node.children.push_back(read_node(ch[i], cpath + "[" + std::to_string(i) + "]", depth + 1, tree));
    }

    void read_operator(const json& j, const std::string& path, std::size_t depth, Node& node, BlobTree& tree) {
        if (node.kind == NodeKind::ricci) {
            check_keys(j, path, {"op", "attr", "children", "n"});
            node.ricci_n = positive(require(j, path, "n", "a positive number"), path + ".n");
        } else {
            check_keys(j, path, {"op", "attr", "children"});
        }
        read_children(j, path, depth, node, tree);
    }

    static Axis axis(const json& obj, const std::string& path) {
        const json& a = require(obj, path, "axis", "\"x\", \"y\" or \"z\"");
        if (a == "x") return Axis::x;
        if (a == "y") return Axis::y;
        if (a == "z") return Axis::z;
        expected(path + ".axis", "\"x\", \"y\" or \"z\"", a);
    }

    void read_warp(const json& j, const std::string& path, std::size_t depth, Node& node, BlobTree& tree) {
        WarpParams& w = node.warp;
        if (node.kind == NodeKind::transform) {
            check_keys(j, path, {"op", "attr", "child", "translate", "rotate_deg", "scale"});
            if (auto it = j.find("translate"); it != j.end()) w.translate = vec3(*it, path + ".translate");
            if (auto it = j.find("rotate_deg"); it != j.end()) w.rotate_deg = vec3(*it, path + ".rotate_deg");
            if (auto it = j.find("scale"); it != j.end()) w.scale = positive(*it, path + ".scale");
        } else {
            check_keys(j, path, {"op", "attr", "child", "axis", "rate"});
            w.axis = axis(j, path);
            w.rate = number(require(j, path, "rate", "a number"), path + ".rate");
        }
        if (j.contains("children") && !j.contains("child"))
            fail(path, std::string("a ") + to_string(node.kind) + " takes one \"child\" object, not \"children\"");
        const json& child = require(j, path, "child", "a node object");
        node.children.push_back(read_node(child, path + ".child", depth + 1, tree));
        if (node.kind == NodeKind::taper || node.kind == NodeKind::bend) {
            const std::string why =
                detail::warp_domain_problem(detail::compile_warp(node.kind, w), support_[node.children[0]]);
            if (!why.empty()) fail(path + ".rate", why);
        }
    }

    // Support (where f may be non-zero) of a node whose children are read.
    Box support_of(const Node& n) const {
        if (is_primitive(n.kind)) return detail::primitive_support(n.kind, n.prim);
        Box b;
        if (is_operator(n.kind)) {
            for (auto c : n.children) b.extend(support_[c]);
            return b;
        }
        return detail::warp_bounds(detail::compile_warp(n.kind, n.warp), support_[n.children[0]]);
    }

private:
    const LoadLimits& limits_;
    std::vector<std::string>& warnings_;
    std::vector<Box> support_;  ///< per node read so far
};

Camera read_camera(const json& j, Reader& reader, const Box& bounds) {
    const std::string path = "camera";
    if (!j.is_object()) expected(path, "an object", j);
    reader.check_keys(j, path,
                      {"eye", "target", "up", "fov_deg", "width", "height", "orthographic", "ortho_height"});
    Camera cam = default_camera(bounds);
    if (auto it = j.find("eye"); it != j.end()) cam.eye = Reader::vec3(*it, path + ".eye");
    if (auto it = j.find("target"); it != j.end()) cam.target = Reader::vec3(*it, path + ".target");
    if (auto it = j.find("up"); it != j.end()) cam.up = Reader::nonzero_vec3(*it, path + ".up");
    if (auto it = j.find("fov_deg"); it != j.end()) {
        cam.fov_deg = Reader::number(*it, path + ".fov_deg");
        if (cam.fov_deg <= 0.0 || cam.fov_deg >= 180.0) expected(path + ".fov_deg", "a number in (0, 180)", *it);
    }
    for (const char* key : {"width", "height"}) {
        if (auto it = j.find(key); it != j.end()) {
            if (!it->is_number_integer() || it->get<long long>() <= 0 || it->get<long long>() > kMaxImageSide)
                expected(path + "." + key, "an integer in [1, " + std::to_string(kMaxImageSide) + "]", *it);
            (std::string(key) == "width" ? cam.width : cam.height) = it->get<int>();
        }
    }
    if (auto it = j.find("orthographic"); it != j.end()) {
        if (!it->is_boolean()) expected(path + ".orthographic", "true or false", *it);
        cam.orthographic = it->get<bool>();
    }
    if (auto it = j.find("ortho_height"); it != j.end())
        cam.ortho_height = Reader::positive(*it, path + ".ortho_height");
    const glm::dvec3 view = cam.target - cam.eye;
    if (glm::dot(view, view) <= 1e-24) fail(path, "expected \"eye\" and \"target\" to differ");
    if (glm::length(glm::cross(glm::normalize(view), glm::normalize(cam.up))) < 1e-6)
        fail(path + ".up", "expected a vector not parallel to the view direction");
    return cam;
}

}  // namespace

std::vector<Box> node_bounds(const BlobTree& tree) {
    // Where the field may be positive (so where its surface can be, iso > 0).
    std::vector<Box> b(tree.nodes.size());
    for (std::size_t i = 0; i < tree.nodes.size(); ++i) {
        const Node& n = tree.nodes[i];
        switch (n.kind) {
        case NodeKind::blend:
        case NodeKind::union_:
        case NodeKind::ricci:
            for (auto c : n.children) b[i].extend(b[c]);
            break;
        case NodeKind::intersection:
            b[i] = b[n.children[0]];
            for (auto c : n.children) b[i] = intersect(b[i], b[c]);
            break;
        case NodeKind::difference:
            b[i] = b[n.children[0]];
            break;
        default:
            if (is_primitive(n.kind)) {
                if (n.prim.weight > 0.0) b[i] = detail::primitive_support(n.kind, n.prim);
            } else {
                b[i] = detail::warp_bounds(detail::compile_warp(n.kind, n.warp), b[n.children[0]]);
            }
        }
    }
    return b;
}

LoadResult parse_model(std::string_view text, const LoadLimits& limits, std::string default_name) {
    LoadResult result;
    if (text.size() > limits.max_file_bytes)
        throw ModelError("file larger than " + std::to_string(limits.max_file_bytes) + " bytes (the size limit)");

    const std::size_t max_json_depth = limits.max_depth * kJsonLevelsPerNode + kJsonSlack;
    json doc;
    try {
        // The callback sees the depth before nested values are built, so a
        // pathologically deep file is rejected without deep recursion anywhere.
        doc = json::parse(text, [&](int depth, json::parse_event_t, json&) {
            if (static_cast<std::size_t>(depth) > max_json_depth) throw TooDeep{};
            return true;
        });
    } catch (const TooDeep&) {
        throw ModelError("invalid JSON: nesting deeper than " + std::to_string(max_json_depth) +
                         " levels (the limit for " + std::to_string(limits.max_depth) + " BlobTree levels)");
    } catch (const json::parse_error& e) {
        std::string msg = e.what();
        const auto at = msg.find("parse error");
        msg = at == std::string::npos ? msg : msg.substr(at);
        throw ModelError("invalid JSON: " + msg);
    } catch (const json::exception& e) {
        // e.g. out_of_range 406 for 1e999: strip nlohmann's "[json.exception...] " tag.
        std::string msg = e.what();
        const auto tag = msg.find("] ");
        if (tag != std::string::npos) msg = msg.substr(tag + 2);
        throw ModelError("invalid JSON: " + msg + " (numbers must be finite)");
    }

    if (!doc.is_object()) throw ModelError("expected a JSON object at the top level, got " + describe(doc));
    Reader reader(limits, result.warnings);
    reader.check_keys(doc, "model", {"name", "iso", "root", "camera", "lights"});
    // Unknown top-level keys are reported by their own name.
    for (auto& w : result.warnings)
        if (w.rfind("model.", 0) == 0) w = w.substr(6);

    Model& m = result.model;
    m.name = std::move(default_name);
    if (auto it = doc.find("name"); it != doc.end()) {
        if (!it->is_string()) expected("name", "a string", *it);
        m.name = it->get<std::string>();
    }
    if (auto it = doc.find("iso"); it != doc.end()) m.iso = Reader::positive(*it, "iso");
    auto root = doc.find("root");
    if (root == doc.end()) throw ModelError("missing key \"root\" (expected the BlobTree's root node)");
    m.tree.root = reader.read_node(*root, "root", 1, m.tree);

    const Box bounds = node_bounds(m.tree)[m.tree.root];
    if (auto it = doc.find("camera"); it != doc.end()) {
        m.camera = read_camera(*it, reader, bounds);
        m.camera_given = true;
    } else {
        m.camera = default_camera(bounds);
    }
    if (auto it = doc.find("lights"); it != doc.end()) {
        if (!it->is_array() || it->size() > kMaxLights)
            expected("lights", "an array of at most " + std::to_string(kMaxLights) + " lights", *it);
        for (std::size_t i = 0; i < it->size(); ++i) {
            const std::string path = "lights[" + std::to_string(i) + "]";
            const json& l = (*it)[i];
            if (!l.is_object()) expected(path, "an object with \"position\"", l);
            reader.check_keys(l, path, {"position"});
            m.lights.push_back(Light{Reader::vec3(Reader::require(l, path, "position", "an array of 3 numbers"),
                                                  path + ".position")});
        }
    }
    if (m.lights.empty()) m.lights.push_back(default_light(m.camera));
    return result;
}

LoadResult load_model_file(const std::string& path, const LoadLimits& limits) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) throw ModelError("cannot read file: no such regular file");
    const auto size = std::filesystem::file_size(path, ec);
    if (ec) throw ModelError("cannot read file: " + ec.message());
    if (size > limits.max_file_bytes)
        throw ModelError("file larger than " + std::to_string(limits.max_file_bytes) + " bytes (the size limit)");
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ModelError("cannot read file");
    std::ostringstream text;
    text << in.rdbuf();
    return parse_model(text.str(), limits, std::filesystem::path(path).stem().string());
}

}  // namespace smarticles::field
