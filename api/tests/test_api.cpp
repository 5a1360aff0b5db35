// The public API through its headers only: errors with their kind, file and
// JSON path; models from text, files and code (and back to JSON); run options
// checked, the run put in the thread count asked for, the camera override;
// drawings handed to a sink in order; the writers.

#include <smarticles/smarticles.hpp>

#include "error_of.hpp"

#include "pdf_check.hpp"  // tests/cli: reads a PDF back

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

using namespace smarticles;

namespace {

constexpr const char* kTwoSpheres = R"({
  "name": "two", "root": { "op": "union", "children": [
    { "prim": "point", "center": [-0.5, 0, 0], "radius": 2, "attr": "left" },
    { "prim": "point", "center": [0.5, 0, 0], "radius": 2, "attr": "right" } ] },
  "camera": { "eye": [1.5, 1.5, 5], "target": [0, 0, 0] }
})";

ModelSpec two_spheres_spec() {
    ModelSpec spec;
    spec.name = "two";
    spec.root = Node::union_({Node::point({-0.5, 0, 0}, 2.0).with_attr("left"),
                              Node::point({0.5, 0, 0}, 2.0).with_attr("right")});
    Camera c;
    c.eye = {1.5, 1.5, 5};
    c.target = {0, 0, 0};
    spec.camera = c;
    return spec;
}

using test::error_of;

std::string read(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

bool same_lines(const Result& a, const Result& b) {
    if (a.lines.size() != b.lines.size()) return false;
    for (std::size_t i = 0; i < a.lines.size(); ++i) {
        const Line &x = a.lines[i], &y = b.lines[i];
        if (x.kind != y.kind || x.stage != y.stage || x.closed != y.closed || x.points.size() != y.points.size())
            return false;
        for (std::size_t j = 0; j < x.points.size(); ++j)
            if (x.points[j].position != y.points[j].position || x.points[j].visible != y.points[j].visible) return false;
    }
    return true;
}

}  // namespace

TEST_CASE("Error") {
    SECTION("parts and one line") {
        const Error e(Error::Kind::model, "expected a positive number, got -1", "root.radius", "bad.json");
        CHECK(e.kind() == Error::Kind::model);
        CHECK(std::string(e.what()) == "bad.json: root.radius: expected a positive number, got -1");
        CHECK(e.json_path() == "root.radius");
        CHECK(e.file() == "bad.json");
        CHECK(e.message() == "expected a positive number, got -1");
        CHECK(e.expected().empty());
        const Error parts(Error::Kind::model, "expected a positive number, got -1", "root.radius", {}, "a positive number", "-1");
        CHECK(parts.expected() == "a positive number");
        CHECK(parts.got() == "-1");
        CHECK(std::string(parts.what()) == "root.radius: expected a positive number, got -1");
    }
    SECTION("without file and path") {
        const Error e(Error::Kind::options, "lod: expected an integer in [1, 10], got 0");
        CHECK(std::string(e.what()) == "lod: expected an integer in [1, 10], got 0");
        CHECK(e.json_path().empty());
    }
    CHECK(std::string(version()) == SMARTICLES_VERSION_STRING);
}

TEST_CASE("Model::parse") {
    SECTION("a valid model") {
        const Model m = Model::parse(kTwoSpheres);
        CHECK(m.name() == "two");
        CHECK(m.iso() == 0.5);
        CHECK(m.node_count() == 3);
        CHECK(m.primitive_count() == 2);
        CHECK(m.depth() == 2);
        CHECK(m.labels() == std::vector<std::string>{"left", "right"});
        CHECK(m.camera_given());
        CHECK(m.camera().eye == Vec3{1.5, 1.5, 5});
        CHECK(m.camera().width == 800);
        CHECK(m.lights().size() == 1);
        const Box b = m.bounds();
        CHECK(b.lo.x == Approx(-2.5));
        CHECK(b.hi.x == Approx(2.5));
        CHECK(m.warnings().empty());
    }
    SECTION("the JSON path of a bad value") {
        const Error e = error_of([] {
            (void)Model::parse(R"({"root": {"op": "blend", "children": [{"prim": "point", "center": [0,0,0], "radius": -1}]}})");
        });
        CHECK(e.kind() == Error::Kind::model);
        CHECK(e.json_path() == "root.children[0].radius");
        CHECK(e.message() == "expected a positive number, got -1");
        CHECK(e.expected() == "a positive number");
        CHECK(e.got() == "-1");
        CHECK(e.file().empty());
    }
    SECTION("the parts come from the loader, not from reading its line") {
        // A got value holding ": " and a path-like text, a key that is missing
        // (an expectation and nothing found), a note after the expectation.
        Error e = error_of([] { (void)Model::parse(R"({"root": {"prim": "point", "center": [0,0,0], "radius": "a: b"}})"); });
        CHECK(e.json_path() == "root.radius");
        CHECK(e.expected() == "a positive number");
        CHECK(e.got() == "\"a: b\"");
        CHECK(std::string(e.what()) == "root.radius: expected a positive number, got \"a: b\"");
        e = error_of([] { (void)Model::parse(R"({"root": {"prim": "point", "center": [0,0,0]}})"); });
        CHECK(e.json_path() == "root");
        CHECK(e.message().rfind("missing key \"radius\" (expected ", 0) == 0);
        CHECK(e.message() == "missing key \"radius\" (expected " + e.expected() + ")");
        CHECK_FALSE(e.expected().empty());
        CHECK(e.got().empty());
        e = error_of([] {
            (void)Model::parse(R"({"root": {"op": "difference", "children": [
                {"prim": "point", "center": [0,0,0], "radius": 1}, {"prim": "point", "center": [0,0,0], "radius": 1}]}})");
        });
        CHECK(e.json_path() == "root.children[1]");
        CHECK(e.expected() == "a shape other than root.children[0]");
        CHECK(e.got().empty());
        CHECK(e.message() == "expected a shape other than root.children[0] (subtracting a copy of the base leaves nothing)");
        // A path too long to print whole keeps its "..." in json_path().
        std::string deep = R"({"prim": "point", "center": [0,0,0], "radius": -2})";
        for (int i = 0; i < 40; ++i) deep = R"({"op": "transform", "child": )" + deep + "}";
        e = error_of([&] { (void)Model::parse(R"({"root": )" + deep + "}"); });
        CHECK(e.json_path().find("...") != std::string::npos);
        CHECK(e.json_path().ends_with(".child.child.radius"));
        CHECK(e.expected() == "a positive number");
        CHECK(e.got() == "-2");
        CHECK(std::string(e.what()) == e.json_path() + ": " + e.message());
    }
    SECTION("a top-level value that is not an object: an expectation without a path") {
        const Error e = error_of([] { (void)Model::parse("[1, 2]"); });
        CHECK(e.json_path().empty());
        CHECK(e.expected() == "a JSON object at the top level");
        CHECK(e.got() == "[1,2]");
        CHECK(std::string(e.what()) == "expected a JSON object at the top level, got [1,2]");
    }
    SECTION("a syntax error has no path") {
        const Error e = error_of([] { (void)Model::parse("{\"root\": "); });
        CHECK(e.kind() == Error::Kind::model);
        CHECK(e.json_path().empty());
        CHECK(e.expected().empty());
        CHECK(e.got().empty());
        CHECK(e.message().rfind("invalid JSON: parse error", 0) == 0);
    }
    SECTION("unknown keys are warnings") {
        const Model m = Model::parse(R"({"root": {"prim": "point", "center": [0,0,0], "radius": 1, "colour": 3}})");
        CHECK(m.warnings() == std::vector<std::string>{"root.colour: unknown key, ignored"});
        CHECK(m.name() == "model");
    }
    SECTION("a model without a surface") {
        const Error e = error_of([] {
            (void)Model::parse(R"({"root": {"prim": "point", "center": [0,0,0], "radius": 1, "weight": -1}})");
        });
        // The loader refuses an iso the field can never reach, at "iso".
        CHECK(e.json_path() == "iso");
        CHECK_THAT(e.message(), Catch::Matchers::Contains("there would be no surface"));
        CHECK(e.expected().rfind("a number below ", 0) == 0);
        CHECK(e.got() == "0.5");
    }
    SECTION("limits") {
        LoadLimits limits;
        limits.max_nodes = 2;
        const Error e = error_of([&] { (void)Model::parse(kTwoSpheres, limits); });
        CHECK(e.message() == "more than 2 nodes (the node limit)");
    }
}

TEST_CASE("Model::load") {
    const auto dir = std::filesystem::temp_directory_path() / "smarticles_test_api";
    std::filesystem::create_directories(dir);
    SECTION("a file, named after its stem when it has no name") {
        const auto path = dir / "ball.json";
        std::ofstream(path) << R"({"root": {"prim": "point", "center": [0,0,0], "radius": 1}})";
        const Model m = Model::load(path.string());
        CHECK(m.name() == "ball");
        CHECK_FALSE(m.camera_given());
    }
    SECTION("a bad file names itself and the path") {
        const auto path = dir / "bad.json";
        std::ofstream(path) << R"({"root": {"prim": "point", "center": [0,0], "radius": 1}})";
        const Error e = error_of([&] { (void)Model::load(path.string()); });
        CHECK(e.kind() == Error::Kind::model);
        CHECK(e.file() == path.string());
        CHECK(e.json_path() == "root.center");
        CHECK(std::string(e.what()) == path.string() + ": root.center: expected an array of 3 numbers, got [0,0]");
    }
    SECTION("a missing file") {
        const Error e = error_of([&] { (void)Model::load((dir / "none.json").string()); });
        CHECK(e.kind() == Error::Kind::io);
        CHECK(e.file() == (dir / "none.json").string());
        CHECK(e.json_path().empty());
    }
}

TEST_CASE("Model::build") {
    SECTION("the same model as the JSON text") {
        const Model built = Model::build(two_spheres_spec());
        const Model parsed = Model::parse(kTwoSpheres);
        CHECK(built.name() == parsed.name());
        CHECK(built.node_count() == parsed.node_count());
        CHECK(built.labels() == parsed.labels());
        CHECK(built.camera().eye == parsed.camera().eye);
        RunOptions o;
        o.threads = 1;
        CHECK(same_lines(built.run(o), parsed.run(o)));
    }
    SECTION("to_json gives a document the loader reads back") {
        ModelSpec spec = two_spheres_spec();
        spec.root = Node::difference({Node::twist(Axis::y, 0.3, Node::line({0, -1, 0}, {0, 1, 0}, 1.5)),
                                      Node::transform({{0.5, 0, 0}, {0, 0, 45}, 0.8}, Node::rect({0, 0, 0}, {1, 0, 0}, {0, 0.5, 0}, 0.5)),
                                      Node::ricci(2.0, {Node::circle({0, 0, 0}, {0, 1, 0}, 1, 0.4),
                                                        Node::disc({0, 0, 1}, {0, 0, 1}, 0.5, 0.3).with_weight(2)})});
        const std::string text = to_json(spec);
        const auto doc = nlohmann::json::parse(text);
        CHECK(doc["root"]["op"] == "difference");
        CHECK(doc["root"]["children"][0]["axis"] == "y");
        CHECK(doc["root"]["children"][1]["rotate_deg"][2] == 45.0);
        CHECK(doc["root"]["children"][2]["children"][1]["weight"] == 2.0);
        const Model m = Model::parse(text);
        CHECK(m.node_count() == 8);
        CHECK(m.warnings().empty());
    }
    SECTION("the JSON path of a bad value in the tree") {
        ModelSpec spec = two_spheres_spec();
        spec.root = Node::union_({Node::point({0, 0, 0}, 1.0), Node::taper(Axis::x, 1.0, Node::point({}, -3.0))});
        const Error e = error_of([&] { (void)Model::build(spec); });
        CHECK(e.kind() == Error::Kind::model);
        CHECK(e.json_path() == "root.children[1].child.radius");
        CHECK(e.message() == "expected a positive number, got -3.0");
    }
    SECTION("a non-finite number") {
        ModelSpec spec;
        spec.root = Node::point({0, NAN, 0}, 1.0);
        const Error e = error_of([&] { (void)Model::build(spec); });
        CHECK(e.json_path() == "root.center[1]");
        CHECK(e.message() == "expected a finite number, got nan");
        CHECK(e.expected() == "a finite number");
        CHECK(e.got() == "nan");
    }
    SECTION("a weight on an operator") {
        ModelSpec spec;
        spec.root = Node::blend({Node::point({}, 1.0)}).with_weight(2.0);
        const Error e = error_of([&] { (void)Model::build(spec); });
        CHECK(e.json_path() == "root.weight");
        CHECK(e.message() == "only primitives take a weight");
    }
    SECTION("the depth limit, before the tree is walked") {
        Node n = Node::point({}, 1.0);
        for (int i = 0; i < 300; ++i) n = Node::transform({}, n);
        ModelSpec spec;
        spec.root = n;
        const Error e = error_of([&] { (void)Model::build(spec); });
        CHECK(e.message() == "nesting deeper than 256 levels (the depth limit)");
        CHECK(e.json_path().size() > 100);
        LoadLimits deep;
        deep.max_depth = 400;
        CHECK(Model::build(spec, deep).depth() == 301);
    }
    SECTION("a bad camera") {
        ModelSpec spec = two_spheres_spec();
        spec.camera->fov_deg = 180;
        const Error e = error_of([&] { (void)Model::build(spec); });
        CHECK(e.json_path() == "camera.fov_deg");
        CHECK_FALSE(e.expected().empty());
        CHECK(e.got() == "180.0");  // as the model document built from the spec writes it
    }
    SECTION("copies share the compiled field") {
        const Model a = Model::build(two_spheres_spec());
        const Model b = a;  // NOLINT: the copy is the point
        CHECK(&a.impl() == &b.impl());
    }
}

TEST_CASE("Model::run") {
    const Model model = Model::parse(kTwoSpheres);
    SECTION("options out of range") {
        RunOptions o;
        o.lod = 0;
        Error e = error_of([&] { (void)model.run(o); });
        CHECK(e.kind() == Error::Kind::options);
        CHECK(e.message() == "lod: expected an integer in [1, 10], got 0");
        o = {};
        o.resolution = 2000;
        CHECK(error_of([&] { (void)model.run(o); }).message() == "resolution: expected an integer in [1, 1024], got 2000");
        o = {};
        o.threads = -1;
        CHECK(error_of([&] { (void)model.run(o); }).kind() == Error::Kind::options);
        o = {};
        o.time_limit = -1;
        CHECK(error_of([&] { (void)model.run(o); }).kind() == Error::Kind::options);
        o = {};
        o.camera = model.camera();
        o.camera->up = {0, 0, 0};
        e = error_of([&] { (void)model.run(o); });
        CHECK(e.kind() == Error::Kind::options);
        CHECK(e.json_path() == "camera.up");
    }
    SECTION("threads: the count asked for, the same lines") {
        RunOptions one;
        one.threads = 1;
        const Result r1 = model.run(one);
        CHECK(r1.stats.threads == 1);
        tbb::task_arena arena(2);
        RunOptions shared;
        shared.arena = &arena;
        const Result r2 = model.run(shared);
        // What the process allows (a host's global_control may cap it).
        const int allowed = static_cast<int>(
            tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
        CHECK(r2.stats.threads == std::min({2, tbb::this_task_arena::max_concurrency(), allowed}));
        CHECK(same_lines(r1, r2));
        CHECK(r1.model == "two");
        CHECK(r1.camera.eye == model.camera().eye);
        CHECK(r1.count(LineKind::crease) == 1);
        CHECK(r1.count(LineKind::silhouette) == 2);
        CHECK(r1.stats.field_evals > 0);
        CHECK_FALSE(r1.partial);
        for (std::size_t i = 0; i < r1.lines.size(); ++i) CHECK(r1.lines[i].id == i);
    }
    SECTION("another camera: other silhouettes, the same crease") {
        RunOptions o;
        o.threads = 1;
        Camera side = model.camera();
        side.eye = {0, 0, 6};
        o.camera = side;
        const Result front = model.run(o);
        CHECK(front.camera.eye == Vec3{0, 0, 6});
        CHECK(front.count(LineKind::crease) == 1);
        RunOptions d;
        d.threads = 1;
        const Result oblique = model.run(d);
        CHECK_FALSE(same_lines(front, oblique));
    }
    SECTION("a progress callback that returns false stops the run, and is not called again") {
        RunOptions o;
        o.threads = 1;
        std::vector<Progress> seen;
        o.on_progress = [&](const Progress& p) {
            seen.push_back(p);
            return p.stage != "polygon processing";
        };
        const Result r = model.run(o);
        CHECK(r.partial);
        CHECK(r.stop_reason == "stopped");
        REQUIRE(seen.size() == 2);
        CHECK(seen[0].stage == "polygonising");
        CHECK(seen[0].fraction <= seen[1].fraction);
        CHECK(r.count(LineKind::crease, Stage::traced) == 0);
    }
    SECTION("an exception from a callback leaves run() as it was thrown") {
        RunOptions o;
        o.threads = 2;
        o.on_line = [](const Line&) -> bool { throw std::logic_error("host gave up"); };
        CHECK_THROWS_MATCHES(model.run(o), std::logic_error, Catch::Message("host gave up"));
    }
    SECTION("events: every traced line, as it is committed") {
        RunOptions o;
        o.threads = 1;
        std::vector<Line> events;
        o.on_line = [&](const Line& l) {
            events.push_back(l);
            return true;
        };
        const Result r = model.run(o);
        REQUIRE(events.size() >= 3);
        for (std::size_t i = 0; i < events.size(); ++i) {
            CHECK(events[i].id == i);
            CHECK(events[i].stage == Stage::traced);
        }
    }
}

TEST_CASE("drawings") {
    RunOptions o;
    o.threads = 1;
    const Result r = Model::parse(kTwoSpheres).run(o);
    DrawOptions all;
    all.hidden = all.rough = true;
    const Drawing d = make_drawing(r, all);
    CHECK(d.width == 800);
    std::vector<std::string> ids;
    for (const auto& l : d.layers) ids.push_back(l.style.id);
    // The eight numbered layers, bottom to top, whatever the options.
    const std::vector<std::string> layers{"6-shading", "8-rough",     "7-hidden",  "5-stipples",
                                          "4-strokes", "3-curvature", "2-creases", "1-silhouettes"};
    CHECK(ids == layers);
    ids.clear();
    for (const auto& l : make_drawing(r).layers) ids.push_back(l.style.id);
    CHECK(ids == layers);

    SECTION("a sink receives every layer and polyline in order") {
        struct Recorder : DrawingSink {
            std::vector<std::string> calls;
            std::vector<std::vector<Vec2>> lines;
            void begin(int w, int h) override { calls.push_back("begin " + std::to_string(w) + "x" + std::to_string(h)); }
            void begin_layer(const LayerStyle& s) override { calls.push_back("layer " + s.id); }
            void polyline(std::span<const Vec2> p) override { lines.emplace_back(p.begin(), p.end()); }
            void end_layer() override { calls.push_back("end layer"); }
            void end() override { calls.push_back("end"); }
        } rec;
        draw(d, rec);
        REQUIRE(rec.calls.size() == 2 + 2 * d.layers.size());
        CHECK(rec.calls.front() == "begin 800x800");
        CHECK(rec.calls[1] == "layer 6-shading");
        CHECK(rec.calls.back() == "end");
        std::vector<std::vector<Vec2>> expected;
        for (const auto& l : d.layers) expected.insert(expected.end(), l.polylines.begin(), l.polylines.end());
        CHECK(rec.lines == expected);
        CHECK_FALSE(rec.lines.empty());
    }
    SECTION("SVG and PNG files") {
        const auto dir = std::filesystem::temp_directory_path() / "smarticles_test_api";
        std::filesystem::create_directories(dir);
        write_svg(d, (dir / "two.svg").string());
        CHECK(read(dir / "two.svg") == to_svg(d));
        CHECK(to_svg(d).rfind("<?xml", 0) == 0);
        write_png(d, (dir / "two.png").string());
        CHECK(read(dir / "two.png").substr(1, 3) == "PNG");
        const Error e = error_of([&] { write_svg(d, "/nonexistent-dir/x.svg"); });
        CHECK(e.kind() == Error::Kind::io);
        CHECK(std::string(e.what()).find("/nonexistent-dir/x.svg") != std::string::npos);
    }
    SECTION("PDF bytes and file: one page of the drawing's size, a stroke per polyline") {
        const test::PdfSummary pdf = test::read_pdf(to_pdf(d));
        CHECK(pdf.header);
        CHECK(pdf.trailer);
        REQUIRE(pdf.media_boxes.size() == 1);
        // 800 pixels at 96 dpi: 211.67 mm, 600 points.
        CHECK(pdf.media_boxes[0] == std::array<double, 4>{0, 0, 600, 600});
        // The page's size is the drawing's, not a square (Cairo leaves out
        // strokes entirely off the page, so the count is of the full page).
        Drawing wide = d;
        wide.width = 640;
        wide.height = 360;
        CHECK(test::read_pdf(to_pdf(wide)).media_boxes == std::vector<std::array<double, 4>>{{0, 0, 480, 270}});
        std::size_t polylines = 0, points = 0;
        for (const auto& l : d.layers)
            for (const auto& pl : l.polylines) ++polylines, points += pl.size();
        REQUIRE(polylines > 0);
        test::PathOps ops;
        for (const std::string& c : pdf.contents) {
            const auto counted = test::path_ops(c);
            ops.moves += counted.moves, ops.lines += counted.lines, ops.strokes += counted.strokes;
        }
        CHECK(ops.strokes == polylines);
        CHECK(ops.moves == polylines);
        CHECK(ops.lines == points - polylines);
        // The hidden layer is dashed: a dash array is set in the content.
        CHECK(std::any_of(pdf.contents.begin(), pdf.contents.end(), [](const std::string& c) { return c.find("] 0 d") != std::string::npos; }));

        const auto dir = std::filesystem::temp_directory_path() / "smarticles_test_api";
        std::filesystem::create_directories(dir);
        write_pdf(d, (dir / "two.pdf").string());
        const test::PdfSummary file = test::read_pdf(read(dir / "two.pdf"));
        CHECK(file.media_boxes == pdf.media_boxes);
        CHECK(file.contents == pdf.contents);
        const Error e = error_of([&] { write_pdf(d, "/nonexistent-dir/x.pdf"); });
        CHECK(e.kind() == Error::Kind::io);
        CHECK(std::string(e.what()).find("/nonexistent-dir/x.pdf") != std::string::npos);
    }
    SECTION("features.json") {
        const auto doc = nlohmann::json::parse(features_json(r));
        CHECK(doc["format"] == "smarticles-features/1");
        CHECK(doc["model"] == "two");
        REQUIRE(doc["lines"].size() == r.lines.size());
        for (std::size_t i = 0; i < r.lines.size(); ++i) {
            CHECK(doc["lines"][i]["kind"] == std::string(to_string(r.lines[i].kind)));
            CHECK(doc["lines"][i]["points"].size() == r.lines[i].points.size());
            CHECK(doc["lines"][i]["visible"][0] == r.lines[i].points[0].visible);
        }
        CHECK(doc["stats"]["field_evals"] == r.stats.field_evals);
        // The cost by stage, through the public Stats into features.json.
        std::uint64_t by_stage = 0;
        for (std::size_t k = 0; k < kStageNames.size(); ++k) {
            CAPTURE(kStageNames[k]);
            by_stage += r.stats.stages[k].field_evals;
            CHECK(doc["stats"]["stages"][kStageNames[k]]["field_evals"] == r.stats.stages[k].field_evals);
        }
        CHECK(by_stage == r.stats.field_evals);
        CHECK(r.stats.points_kept > 0);
        CHECK(doc["stats"]["points_kept"] == r.stats.points_kept);
        CHECK(doc["camera"]["eye"][2] == 5.0);
    }
}

TEST_CASE("styles: a run lays the style's strokes and the drawing shows them its way") {
    const Model pear = Model::load(std::string(SMARTICLES_SOURCE_DIR) + "/models/pear.json");
    const Style hatched = Style::load("hatched");
    CHECK(hatched.name() == "hatched");
    CHECK(hatched.illustrates());
    CHECK_FALSE(Style().illustrates());
    CHECK(Style::presets().front() == "outline");
    RunOptions o;
    o.threads = 2;
    const Result plain = pear.run(o);
    CHECK(plain.strokes.empty());
    o.style = &hatched;
    const Result r = pear.run(o);
    REQUIRE(r.strokes.size() > 20);
    for (const Stroke& s : r.strokes) {
        CHECK((s.direction == StrokeDirection::principal1 || s.direction == StrokeDirection::principal2));
        CHECK(to_string(s.style) == "long");
        REQUIRE(s.normals.size() == s.points.size());
        for (const LinePoint& p : s.points) CHECK(std::abs(pear.sample(p.position).value - pear.iso()) <= 1e-4);
    }
    // The outlines are the style's business no more than the seed's.
    CHECK(r.lines.size() == plain.lines.size());
    // The drawing: one path per stroke in 4-strokes, in the style's colour and width.
    const Style custom = Style::parse(R"({"extends": "hatched", "layers": {"strokes": {"colour": "#aa0000", "width": 0.4}}})");
    DrawOptions d;
    d.style = &custom;
    const Drawing drawing = make_drawing(r, d);
    const DrawingLayer* strokes = nullptr;
    for (const DrawingLayer& l : drawing.layers)
        if (l.style.id == "4-strokes") strokes = &l;
    REQUIRE(strokes != nullptr);
    CHECK(strokes->style.colour == "#aa0000");
    CHECK(strokes->style.stroke_width < 0.5);
    CHECK(strokes->strokes.size() > 20);
    CHECK(to_svg(drawing).find("stroke=\"#aa0000\"") != std::string::npos);
    // features.json carries them.
    const auto doc = nlohmann::json::parse(features_json(r));
    CHECK(doc["strokes"].size() == r.strokes.size());

    SECTION("style errors are Errors of kind options with the place") {
        const Error e = test::error_of([] { (void)Style::parse(R"({"strokes": [{"steps": 0}]})"); });
        CHECK(e.kind() == Error::Kind::options);
        CHECK(e.json_path() == "strokes[0].steps");
        CHECK(e.expected() == "a whole number from 1 to 1000");
        CHECK(e.got() == "0");
        const Error f = test::error_of([] { (void)Style::load("/nonexistent/style.json"); });
        CHECK(f.file() == "/nonexistent/style.json");
        const Error g = test::error_of([] { (void)Style::preset("sketchy"); });
        CHECK(g.message().find("no preset named 'sketchy'") != std::string::npos);
        // A shading request the model cannot satisfy is refused by the run, before the work.
        const Style leaf = Style::parse(R"({"shading": {"primitives": [{"attr": "leaf"}]}})");
        RunOptions lo;
        lo.style = &leaf;
        const Error h = test::error_of([&] { (void)pear.run(lo); });
        CHECK(h.kind() == Error::Kind::options);
        CHECK(h.message().find("shading.primitives[0].attr: no primitive is labelled \"leaf\"") != std::string::npos);
    }
}
