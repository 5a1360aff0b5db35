#include "style/style.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <initializer_list>
#include <sstream>

namespace smarticles::style {

using nlohmann::json;
using blackboard::StrokeDirection;
using blackboard::StrokeStyle;

StyleError::StyleError(std::string json_path, const std::string& message, std::string expected, std::string got)
    : std::runtime_error(json_path.empty() ? message : json_path + ": " + message), path_(std::move(json_path)),
      message_(message), expected_(std::move(expected)), got_(std::move(got)) {}

StyleError StyleError::in_file(const std::string& file) const {
    StyleError e("", file + ": " + what(), expected_, got_);
    e.path_ = path_;
    e.message_ = message_;
    e.file_ = file;
    return e;
}

namespace {

// --- Presets -------------------------------------------------------------------
// Each is the file docs/styles/NAME.json holds (a test compares them).

constexpr std::string_view kOutline = R"({
  "name": "outline",
  "strokes": []
}
)";

constexpr std::string_view kHatched = R"({
  "name": "hatched",
  "layers": {
    "strokes": {"width": 0.7, "colour": "#202020", "opacity": 0.9}
  },
  "strokes": [
    {
      "name": "hatching",
      "direction": "principal2",
      "style": "long",
      "seeds": "mesh",
      "density": 4.0,
      "steps": 5,
      "step_scale": 0.5,
      "spacing": 0.2,
      "spacing_limit": 4,
      "lighting": {"lower": 0.0, "upper": 0.5}
    },
    {
      "name": "cross-hatching",
      "direction": "principal1",
      "style": "long",
      "seeds": "mesh",
      "density": 3.0,
      "steps": 4,
      "step_scale": 0.5,
      "spacing": 0.2,
      "spacing_limit": 4,
      "lighting": {"lower": -0.3, "upper": 0.15}
    }
  ]
}
)";

constexpr std::string_view kStippled = R"({
  "name": "stippled",
  "layers": {
    "stipples": {"radius": 0.9, "colour": "#101010"}
  },
  "strokes": [
    {
      "name": "stipples",
      "direction": "wander",
      "style": "stipple",
      "seeds": "mesh",
      "density": 3.0,
      "steps": 6,
      "step_scale": 0.5,
      "wander": 0.8,
      "spacing": 0.08,
      "spacing_limit": 1,
      "lighting": {"lower": -0.3, "upper": 0.8}
    }
  ]
}
)";

constexpr std::string_view kShaded = R"({
  "name": "shaded",
  "layers": {
    "shading": {"opacity": 0.85}
  },
  "shading": {"by_attr": true}
}
)";

constexpr std::string_view kConcept = R"({
  "name": "concept",
  "layers": {
    "strokes": {"width": 0.6, "colour": "#303030", "opacity": 0.85},
    "stipples": {"radius": 0.7, "colour": "#202020"},
    "shading": {"opacity": 0.7}
  },
  "strokes": [
    {
      "name": "hatching",
      "direction": "principal2",
      "style": "curved",
      "seeds": "mesh",
      "density": 1.5,
      "steps": 4,
      "step_scale": 0.5,
      "spacing": 0.25,
      "spacing_limit": 4,
      "lighting": {"lower": 0.0, "upper": 0.35}
    },
    {
      "name": "stipples",
      "direction": "wander",
      "style": "stipple",
      "seeds": "mesh",
      "density": 1.5,
      "steps": 5,
      "step_scale": 0.5,
      "spacing": 0.1,
      "spacing_limit": 1,
      "lighting": {"lower": -0.5, "upper": 0.1}
    }
  ],
  "shading": {"by_attr": true}
}
)";

struct Preset {
    std::string_view name, text;
};
constexpr Preset kPresets[] = {
    {"outline", kOutline}, {"hatched", kHatched}, {"stippled", kStippled}, {"shaded", kShaded}, {"concept", kConcept}};

// --- Parsing -------------------------------------------------------------------------

std::string kind_of(const json& j) {
    switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return j.get<bool>() ? "true" : "false";
    case json::value_t::string: {
        std::string s = j.get<std::string>();
        if (s.size() > 40) s = s.substr(0, 40) + "...";
        return "\"" + s + "\"";
    }
    case json::value_t::array: return "an array";
    case json::value_t::object: return "an object";
    default: {
        std::string s = j.dump();
        return s.size() > 40 ? s.substr(0, 40) + "..." : s;
    }
    }
}

[[noreturn]] void expected(const std::string& path, const std::string& what, const json& got) {
    throw StyleError(path, "expected " + what + ", got " + kind_of(got), what, kind_of(got));
}

std::string key(const std::string& path, std::string_view k) { return path.empty() ? std::string(k) : path + "." + std::string(k); }
std::string index(const std::string& path, std::size_t i) { return path + "[" + std::to_string(i) + "]"; }

void check_keys(const json& j, const std::string& path, std::initializer_list<std::string_view> allowed) {
    for (auto it = j.begin(); it != j.end(); ++it) {
        bool ok = false;
        for (std::string_view a : allowed) ok = ok || a == it.key();
        if (!ok) {
            std::string list;
            for (std::string_view a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
            throw StyleError(key(path, it.key()), "unknown key (expected one of: " + list + ")", "one of: " + list,
                             "\"" + it.key() + "\"");
        }
    }
}

const json& object(const json& j, const std::string& path) {
    if (!j.is_object()) expected(path, "an object", j);
    return j;
}

double number(const json& j, const std::string& path, double lo, double hi) {
    const std::string range = "a number from " + json(lo).dump() + " to " + json(hi).dump();
    if (!j.is_number()) expected(path, range, j);
    const double v = j.get<double>();
    if (!std::isfinite(v) || v < lo || v > hi) expected(path, range, j);
    return v;
}

std::size_t whole(const json& j, const std::string& path, std::size_t lo, std::size_t hi) {
    const std::string range = "a whole number from " + std::to_string(lo) + " to " + std::to_string(hi);
    if (!j.is_number_integer() && !j.is_number_unsigned()) expected(path, range, j);
    if (j.is_number_integer() && j.get<std::int64_t>() < 0) expected(path, range, j);
    const auto v = j.get<std::uint64_t>();
    if (v < lo || v > hi) expected(path, range, j);
    return static_cast<std::size_t>(v);
}

bool boolean(const json& j, const std::string& path) {
    if (!j.is_boolean()) expected(path, "true or false", j);
    return j.get<bool>();
}

std::string colour(const json& j, const std::string& path) {
    const std::string what = "a colour \"#rrggbb\"";
    if (!j.is_string()) expected(path, what, j);
    const std::string s = j.get<std::string>();
    bool ok = s.size() == 7 && s[0] == '#';
    for (std::size_t i = 1; ok && i < s.size(); ++i) ok = std::isxdigit(static_cast<unsigned char>(s[i])) != 0;
    if (!ok) expected(path, what, j);
    return s;
}


glm::dvec3 point(const json& j, const std::string& path) {
    const std::string what = "a point [x, y, z] of finite numbers";
    if (!j.is_array() || j.size() != 3) expected(path, what, j);
    glm::dvec3 p;
    for (int i = 0; i < 3; ++i) {
        if (!j[static_cast<std::size_t>(i)].is_number()) expected(index(path, static_cast<std::size_t>(i)), "a finite number", j[static_cast<std::size_t>(i)]);
        p[i] = j[static_cast<std::size_t>(i)].get<double>();
        if (!std::isfinite(p[i]) || std::abs(p[i]) > 1e7)
            expected(index(path, static_cast<std::size_t>(i)), "a finite number within +-1e+07", j[static_cast<std::size_t>(i)]);
    }
    return p;
}

std::string one_of(const json& j, const std::string& path, std::initializer_list<std::string_view> names) {
    std::string list;
    for (std::string_view n : names) list += (list.empty() ? "" : ", ") + std::string(n);
    const std::string what = "one of " + list;
    if (!j.is_string()) expected(path, what, j);
    const std::string s = j.get<std::string>();
    for (std::string_view n : names)
        if (n == s) return s;
    expected(path, what, j);
}

LayerLook layer(const json& j, const std::string& path, LayerLook look) {
    object(j, path);
    check_keys(j, path, {"width", "colour", "opacity", "cap", "join", "dashed", "radius"});
    if (auto it = j.find("width"); it != j.end()) look.width = number(*it, key(path, "width"), 0.0, 100.0);
    if (auto it = j.find("colour"); it != j.end()) look.colour = colour(*it, key(path, "colour"));
    if (auto it = j.find("opacity"); it != j.end()) look.opacity = number(*it, key(path, "opacity"), 0.0, 1.0);
    if (auto it = j.find("cap"); it != j.end()) look.cap = one_of(*it, key(path, "cap"), {"butt", "round", "square"});
    if (auto it = j.find("join"); it != j.end()) look.join = one_of(*it, key(path, "join"), {"miter", "round", "bevel"});
    if (auto it = j.find("dashed"); it != j.end()) look.dashed = boolean(*it, key(path, "dashed"));
    if (auto it = j.find("radius"); it != j.end()) look.radius = number(*it, key(path, "radius"), 0.0, 100.0);
    return look;
}

engine::StrokeFamily family(const json& j, const std::string& path, std::size_t i) {
    object(j, path);
    check_keys(j, path, {"name", "direction", "style", "seeds", "density", "steps", "step_scale", "max_normal_angle_deg",
                         "curvature_sign", "spacing", "spacing_limit", "every", "half", "wander", "flock", "lighting",
                         "silhouette_prune", "principal", "start", "target", "start2", "target2", "count"});
    engine::StrokeFamily f;
    f.name = "strokes[" + std::to_string(i) + "]";
    if (auto it = j.find("name"); it != j.end()) {
        if (!it->is_string() || it->get<std::string>().empty() || it->get<std::string>().size() > 64)
            expected(key(path, "name"), "a name of 1 to 64 characters", *it);
        f.name = it->get<std::string>();
    }
    if (auto it = j.find("direction"); it != j.end()) {
        const std::string d = one_of(*it, key(path, "direction"),
                                     {"principal1", "principal2", "contour", "horizontal", "vertical", "diagonal", "wander",
                                      "seek", "centroid"});
        f.direction = *blackboard::stroke_direction_from(d);
    }
    if (auto it = j.find("style"); it != j.end())
        f.style = *blackboard::stroke_style_from(one_of(*it, key(path, "style"), {"long", "dotted", "stipple", "short", "curved"}));
    if (auto it = j.find("seeds"); it != j.end()) {
        const std::string s = one_of(*it, key(path, "seeds"), {"mesh", "silhouette", "seek"});
        f.seeds = s == "mesh" ? engine::StrokeSeeds::mesh : s == "silhouette" ? engine::StrokeSeeds::silhouette : engine::StrokeSeeds::seek;
    }
    if (f.direction == StrokeDirection::seek) f.seeds = engine::StrokeSeeds::seek;
    if (auto it = j.find("density"); it != j.end()) f.density = number(*it, key(path, "density"), 0.0, 100.0);
    if (auto it = j.find("steps"); it != j.end()) f.steps = whole(*it, key(path, "steps"), 1, 1000);
    if (auto it = j.find("step_scale"); it != j.end()) {
        f.step_scale = number(*it, key(path, "step_scale"), 0.0, 10.0);
        if (f.step_scale <= 0.0) expected(key(path, "step_scale"), "a number above 0, at most 10", *it);
    }
    if (auto it = j.find("max_normal_angle_deg"); it != j.end())
        f.max_normal_angle_deg = number(*it, key(path, "max_normal_angle_deg"), 0.0, 180.0);
    if (auto it = j.find("curvature_sign"); it != j.end()) f.stop_at_curvature_sign = boolean(*it, key(path, "curvature_sign"));
    if (auto it = j.find("spacing"); it != j.end()) f.spacing = number(*it, key(path, "spacing"), 0.0, 10.0);
    if (auto it = j.find("spacing_limit"); it != j.end()) f.spacing_limit = whole(*it, key(path, "spacing_limit"), 1, 1000);
    if (auto it = j.find("every"); it != j.end()) f.every = whole(*it, key(path, "every"), 0, 1000);
    if (auto it = j.find("half"); it != j.end()) f.half = whole(*it, key(path, "half"), 0, 1000);
    if (f.every > 0 && f.half == 0 && f.style != StrokeStyle::dotted && f.style != StrokeStyle::stipple)
        throw StyleError(key(path, "half"), "short strokes from a path (every > 0) need half > 0",
                         "a whole number from 1 to 1000", "0");
    if (auto it = j.find("wander"); it != j.end()) f.wander = number(*it, key(path, "wander"), 0.0, 10.0);
    if (auto it = j.find("flock"); it != j.end()) {
        const std::string p = key(path, "flock");
        object(*it, p);
        check_keys(*it, p, {"separation", "alignment", "cohesion", "radius"});
        if (auto w = it->find("separation"); w != it->end()) f.flock.separation = number(*w, key(p, "separation"), -100.0, 100.0);
        if (auto w = it->find("alignment"); w != it->end()) f.flock.alignment = number(*w, key(p, "alignment"), -100.0, 100.0);
        if (auto w = it->find("cohesion"); w != it->end()) f.flock.cohesion = number(*w, key(p, "cohesion"), -100.0, 100.0);
        if (auto w = it->find("radius"); w != it->end()) f.flock.radius = number(*w, key(p, "radius"), 0.0, 1e6);
    }
    if (auto it = j.find("lighting"); it != j.end()) {
        const std::string p = key(path, "lighting");
        if (it->is_boolean()) {
            f.lighting.enabled = it->get<bool>();
        } else {
            if (!it->is_object()) expected(p, "an object {\"lower\": lt, \"upper\": ut} or false", *it);
            check_keys(*it, p, {"lower", "upper"});
            if (auto w = it->find("lower"); w != it->end()) f.lighting.lower = number(*w, key(p, "lower"), -1.0, 1.0);
            if (auto w = it->find("upper"); w != it->end()) f.lighting.upper = number(*w, key(p, "upper"), -1.0, 1.0);
            if (f.lighting.lower > f.lighting.upper)
                throw StyleError(key(p, "upper"), "upper must not be below lower",
                                 "a number from " + json(f.lighting.lower).dump() + " to 1", json(f.lighting.upper).dump());
        }
    }
    if (auto it = j.find("silhouette_prune"); it != j.end()) f.silhouette_prune = number(*it, key(path, "silhouette_prune"), 0.0, 1.0);
    if (auto it = j.find("principal"); it != j.end())
        f.principal = *blackboard::stroke_direction_from(one_of(*it, key(path, "principal"), {"principal1", "principal2"}));
    if (f.seeds == engine::StrokeSeeds::seek) {
        for (const char* k : {"start", "target"})
            if (!j.contains(k))
                throw StyleError(key(path, k), "seek strokes need a start and a target point", "a point [x, y, z]", "nothing");
        f.start = point(j.at("start"), key(path, "start"));
        f.target = point(j.at("target"), key(path, "target"));
        if (auto it = j.find("count"); it != j.end()) f.count = whole(*it, key(path, "count"), 0, 10000);
        if (f.count > 0) {
            for (const char* k : {"start2", "target2"})
                if (!j.contains(k))
                    throw StyleError(key(path, k), "strokes between two seek paths (count > 0) need start2 and target2",
                                     "a point [x, y, z]", "nothing");
            f.start2 = point(j.at("start2"), key(path, "start2"));
            f.target2 = point(j.at("target2"), key(path, "target2"));
        }
    } else {
        for (const char* k : {"start", "target", "start2", "target2", "count"})
            if (j.contains(k))
                throw StyleError(key(path, k), "only seek strokes take start, target, start2, target2 and count",
                                 "\"seeds\": \"seek\" or \"direction\": \"seek\"", "seeds \"" +
                                     std::string(f.seeds == engine::StrokeSeeds::mesh ? "mesh" : "silhouette") + "\"");
    }
    return f;
}

void shading(const json& j, const std::string& path, engine::IllustrationOptions& o) {
    object(j, path);
    check_keys(j, path, {"by_attr", "silhouettes", "neighbourhood", "lines", "primitives"});
    if (auto it = j.find("by_attr"); it != j.end()) o.shade_by_attr = boolean(*it, key(path, "by_attr"));
    if (auto it = j.find("silhouettes"); it != j.end()) {
        if (it->is_boolean() && !it->get<bool>()) o.shade_silhouettes.reset();
        else o.shade_silhouettes = rgb(colour(*it, key(path, "silhouettes")));
    }
    if (auto it = j.find("neighbourhood"); it != j.end())
        o.shade_neighbourhood = static_cast<int>(whole(*it, key(path, "neighbourhood"), 1, 64));
    if (auto it = j.find("lines"); it != j.end()) {
        const std::string p = key(path, "lines");
        if (!it->is_array() || it->size() > kMaxShades) expected(p, "an array of at most 4096 line shades", *it);
        o.shading.lines.clear();
        for (std::size_t i = 0; i < it->size(); ++i) {
            const std::string q = index(p, i);
            const json& e = object((*it)[i], q);
            check_keys(e, q, {"skeleton", "colour", "neighbourhood"});
            engine::LineShade s;
            if (!e.contains("skeleton")) throw StyleError(key(q, "skeleton"), "a line shade needs a skeleton", "a point or an array of points", "nothing");
            const json& sk = e.at("skeleton");
            if (sk.is_array() && !sk.empty() && sk[0].is_number()) {
                s.skeleton.push_back(point(sk, key(q, "skeleton")));
            } else {
                if (!sk.is_array() || sk.empty() || sk.size() > 100000)
                    expected(key(q, "skeleton"), "a point or an array of 1 to 100000 points", sk);
                for (std::size_t k = 0; k < sk.size(); ++k) s.skeleton.push_back(point(sk[k], index(key(q, "skeleton"), k)));
            }
            if (auto c = e.find("colour"); c != e.end()) s.colour = rgb(colour(*c, key(q, "colour")));
            if (auto n = e.find("neighbourhood"); n != e.end()) s.neighbourhood = static_cast<int>(whole(*n, key(q, "neighbourhood"), 1, 64));
            o.shading.lines.push_back(std::move(s));
        }
    }
    if (auto it = j.find("primitives"); it != j.end()) {
        const std::string p = key(path, "primitives");
        if (!it->is_array() || it->size() > kMaxShades) expected(p, "an array of at most 4096 primitive shades", *it);
        o.shading.primitives.clear();
        for (std::size_t i = 0; i < it->size(); ++i) {
            const std::string q = index(p, i);
            const json& e = object((*it)[i], q);
            check_keys(e, q, {"attr", "point", "colour", "blend"});
            engine::PrimitiveShade s;
            if (auto a = e.find("attr"); a != e.end()) {
                if (!a->is_string() || a->get<std::string>().empty()) expected(key(q, "attr"), "an attribute label", *a);
                s.attr = a->get<std::string>();
            }
            if (auto pt = e.find("point"); pt != e.end()) s.point = point(*pt, key(q, "point"));
            if (s.attr.empty() == !s.point)
                throw StyleError(q, "a primitive shade names its primitive by \"attr\" or by \"point\", one of them",
                                 "\"attr\" or \"point\"", s.attr.empty() ? "neither" : "both");
            if (auto c = e.find("colour"); c != e.end()) s.colour = rgb(colour(*c, key(q, "colour")));
            if (auto b = e.find("blend"); b != e.end()) s.blend = boolean(*b, key(q, "blend"));
            o.shading.primitives.push_back(std::move(s));
        }
    }
}

void apply_json(const json& j, Style& s) {
    object(j, "");
    check_keys(j, "", {"format", "name", "extends", "background", "layers", "curve_scale", "width_by_depth", "resolution",
                       "strokes", "shading"});
    if (auto it = j.find("format"); it != j.end())
        if (!it->is_string() || it->get<std::string>() != "smarticles-style/1")
            expected("format", "\"smarticles-style/1\"", *it);
    if (auto it = j.find("name"); it != j.end()) {
        if (!it->is_string() || it->get<std::string>().empty() || it->get<std::string>().size() > 64)
            expected("name", "a name of 1 to 64 characters", *it);
        s.name = it->get<std::string>();
    }
    if (auto it = j.find("background"); it != j.end()) {
        s.background = colour(*it, "background");
        s.illustration.shading.background = rgb(*s.background);
    }
    if (auto it = j.find("layers"); it != j.end()) {
        object(*it, "layers");
        for (auto l = it->begin(); l != it->end(); ++l) {
            bool known = false;
            for (std::string_view n : kLayerNames) known = known || n == l.key();
            if (!known) {
                std::string list;
                for (std::string_view n : kLayerNames) list += (list.empty() ? "" : ", ") + std::string(n);
                throw StyleError("layers." + l.key(), "unknown layer (expected one of: " + list + ")", "one of: " + list,
                                 "\"" + l.key() + "\"");
            }
            s.layers[l.key()] = layer(l.value(), "layers." + l.key(), s.layers[l.key()]);
        }
    }
    if (auto it = j.find("curve_scale"); it != j.end()) s.curve_scale = number(*it, "curve_scale", 0.0, 10.0);
    if (auto it = j.find("width_by_depth"); it != j.end()) s.width_by_depth = boolean(*it, "width_by_depth");
    if (auto it = j.find("resolution"); it != j.end())
        s.illustration.resolution = static_cast<int>(whole(*it, "resolution", 0, 1024));
    if (auto it = j.find("strokes"); it != j.end()) {
        if (!it->is_array() || it->size() > kMaxFamilies) expected("strokes", "an array of at most 64 stroke families", *it);
        s.illustration.strokes.clear();
        for (std::size_t i = 0; i < it->size(); ++i) s.illustration.strokes.push_back(family((*it)[i], index("strokes", i), i));
    }
    if (auto it = j.find("shading"); it != j.end()) shading(*it, "shading", s.illustration);
}

json parse_json(std::string_view text) {
    if (text.size() > kMaxStyleBytes)
        throw StyleError("", "style larger than " + std::to_string(kMaxStyleBytes) + " bytes (the size limit)");
    try {
        return json::parse(text.begin(), text.end(), nullptr, true, false);
    } catch (const json::parse_error& e) {
        std::string what = e.what();
        if (const auto p = what.find("parse error"); p != std::string::npos) what = what.substr(p);
        throw StyleError("", "not valid JSON: " + what);
    }
}

}  // namespace

glm::dvec3 rgb(const std::string& hex) {
    const auto h = [&](std::size_t i) { return std::stoi(hex.substr(i, 2), nullptr, 16) / 255.0; };
    return {h(1), h(3), h(5)};
}

render::DrawingStyle drawing_style(const Style& style) {
    render::DrawingStyle d;
    for (std::size_t i = 0; i < std::size(kLayerNames); ++i) {
        const auto it = style.layers.find(kLayerNames[i]);
        if (it == style.layers.end()) continue;
        const LayerLook& look = it->second;
        // kLayerNames lists the layers in render::LayerId's order.
        const auto id = static_cast<render::LayerId>(i);
        render::Style& s = d[id];
        if (look.width) s.width = *look.width;
        if (look.colour) s.colour = *look.colour;
        if (look.opacity) s.opacity = *look.opacity;
        if (look.dashed) s.dashed = *look.dashed;
        if (look.cap) s.cap = *look.cap == "butt" ? render::LineCap::butt : *look.cap == "square" ? render::LineCap::square : render::LineCap::round;
        if (look.join) s.join = *look.join == "miter" ? render::LineJoin::miter : *look.join == "bevel" ? render::LineJoin::bevel : render::LineJoin::round;
        if (look.radius) {
            if (id == render::LayerId::stipples) d.stipple_radius = *look.radius;
            else d.dot_radius = *look.radius;
        }
    }
    if (style.background) d.background = *style.background;
    if (style.curve_scale) d.curve_scalar = *style.curve_scale;
    if (style.width_by_depth) d.width_by_depth = *style.width_by_depth;
    return d;
}

std::vector<std::string> preset_names() {
    std::vector<std::string> out;
    for (const Preset& p : kPresets) out.emplace_back(p.name);
    return out;
}

namespace {

/// "outline, hatched, ...": the presets for messages.
std::string preset_list() {
    std::string list;
    for (const Preset& p : kPresets) list += (list.empty() ? "" : ", ") + std::string(p.name);
    return list;
}

bool is_preset(std::string_view name) {
    for (const Preset& p : kPresets)
        if (p.name == name) return true;
    return false;
}

}  // namespace

std::string preset_text(std::string_view name) {
    for (const Preset& p : kPresets)
        if (p.name == name) return std::string(p.text);
    const std::string list = preset_list();
    throw StyleError("", "no preset named '" + std::string(name) + "' (the presets: " + list + ")", "one of: " + list,
                     std::string(name));
}

Style preset(std::string_view name) {
    Style s;
    apply_json(parse_json(preset_text(name)), s);
    return s;
}

Style parse_style(std::string_view text) {
    const json j = parse_json(text);
    Style s;
    if (j.is_object())
        if (auto it = j.find("extends"); it != j.end()) {
            if (!it->is_string() || !is_preset(it->get<std::string>()))
                expected("extends", "a preset name (" + preset_list() + ")", *it);
            s = preset(it->get<std::string>());
        }
    apply_json(j, s);
    return s;
}

Style load_style(const std::string& name_or_path) {
    if (is_preset(name_or_path)) return preset(name_or_path);
    std::ifstream in(name_or_path, std::ios::binary);
    if (!in)
        throw StyleError("", "neither a preset (" + preset_list() + ") nor a readable file").in_file(name_or_path);
    std::string text;
    text.resize(kMaxStyleBytes + 1);
    in.read(text.data(), static_cast<std::streamsize>(text.size()));
    text.resize(static_cast<std::size_t>(in.gcount()));
    try {
        return parse_style(text);
    } catch (const StyleError& e) {
        throw e.in_file(name_or_path);
    }
}

}  // namespace smarticles::style
