// The model loader (SPEC §2) on malformed input: every bad model gives one
// ModelError line naming the JSON path and what was expected, and the CLI
// (`smarticles info FILE`) prints that line on stderr and exits with status 2.
// Also: warnings for unknown keys, defaults, the depth and node limits, and
// the shipped models/*.json.

#include "field/evaluator.hpp"
#include "field/loader.hpp"

#include <catch2/catch.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <limits>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

using namespace smarticles;
using field::LoadLimits;
using field::ModelError;
namespace fs = std::filesystem;

namespace {

// ---------------------------------------------------------------------------
// Scratch files and running the CLI

// A directory of this process's scratch files, removed at exit.
struct ScratchDir {
    fs::path path;
    ScratchDir() {
        path = fs::temp_directory_path() / ("smarticles-test-loader-" + std::to_string(::getpid()));
        fs::create_directories(path);
    }
    ~ScratchDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
};

const fs::path& scratch() {
    static ScratchDir dir;
    return dir.path;
}

fs::path write_file(const std::string& name, const std::string& text) {
    const fs::path p = scratch() / name;
    std::ofstream out(p, std::ios::binary);
    out << text;
    REQUIRE(out.good());
    return p;
}

std::string read_text(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

std::vector<std::string> split_lines(const std::string& text) {
    std::vector<std::string> lines;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    return lines;
}

std::string shell_quote(const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
}

struct CliRun {
    int status = -1;
    std::string out;
    std::vector<std::string> err;  ///< stderr, by line
};

// Runs `smarticles info MODEL EXTRA...` with stdout and stderr captured.
CliRun run_info(const fs::path& model, const std::string& extra_args = "") {
    const fs::path out = scratch() / "stdout.txt", err = scratch() / "stderr.txt";
    const std::string cmd = shell_quote(SMARTICLES_CLI) + " info " + shell_quote(model.string()) + " " +
                            extra_args + " >" + shell_quote(out.string()) + " 2>" + shell_quote(err.string());
    const int rc = std::system(cmd.c_str());
    REQUIRE(rc != -1);
    REQUIRE(WIFEXITED(rc));
    CliRun r;
    r.status = WEXITSTATUS(rc);
    r.out = read_text(out);
    r.err = split_lines(read_text(err));
    return r;
}

// ---------------------------------------------------------------------------
// Cases

enum class Match { exact, prefix };

struct Case {
    std::string name;     ///< section name
    std::string json;     ///< the model text
    std::string message;  ///< ModelError::what(), or its beginning (Match::prefix)
    Match match = Match::exact;
};

// What parse_model throws for `text`: the ModelError's message.
std::string model_error(const std::string& text, const LoadLimits& limits = {}) {
    try {
        (void)field::parse_model(text, limits);
    } catch (const ModelError& e) {
        return e.what();
    }
    FAIL("parse_model accepted the model");
    return {};
}

void check_message(const std::string& what, const Case& c) {
    CHECK(what.find('\n') == std::string::npos);
    if (c.match == Match::exact) {
        CHECK(what == c.message);
    } else {
        CHECK_THAT(what, Catch::Matchers::StartsWith(c.message));
    }
}

// The CLI on the same text: status 2, nothing on stdout, one stderr line
// holding the file name and the message.
void check_cli(const fs::path& file, const std::string& message, const std::string& extra_args = "") {
    const CliRun r = run_info(file, extra_args);
    CAPTURE(file.string(), extra_args);
    CHECK(r.status == 2);
    CHECK(r.out.empty());
    REQUIRE(r.err.size() == 1);
    CHECK_THAT(r.err[0], Catch::Matchers::StartsWith("smarticles: error: "));
    CHECK_THAT(r.err[0], Catch::Matchers::Contains(file.string()));
    CHECK_THAT(r.err[0], Catch::Matchers::Contains(message));
}

// Both ways: the library and the CLI.
void check_rejected(const Case& c, const LoadLimits& limits = {}, const std::string& cli_args = "") {
    CAPTURE(c.json.size() > 300 ? c.json.substr(0, 300) + "..." : c.json);
    check_message(model_error(c.json, limits), c);
    check_cli(write_file("case.json", c.json), c.message, cli_args);
}

void check_cases(const std::vector<Case>& cases) {
    for (const Case& c : cases) {
        DYNAMIC_SECTION(c.name) { check_rejected(c); }
    }
}

const std::string kPoint = R"({"prim": "point", "center": [0, 0, 0], "radius": 1})";

std::string with_root(const std::string& root) { return R"({"root": )" + root + "}"; }

// A BlobTree `levels` deep: blends with one child each, down to a point.
std::string nested_blends(std::size_t levels) {
    std::string s;
    const std::string open = R"({"op": "blend", "children": [)", close = "]}";
    s.reserve(levels * (open.size() + close.size()) + kPoint.size() + 16);
    s += R"({"root": )";
    for (std::size_t i = 1; i < levels; ++i) s += open;
    s += kPoint;
    for (std::size_t i = 1; i < levels; ++i) s += close;
    s += "}";
    return s;
}

// A blend of `points` point primitives (points + 1 nodes).
std::string wide_blend(std::size_t points) {
    std::string s = R"({"root": {"op": "blend", "children": [)";
    for (std::size_t i = 0; i < points; ++i) s += (i ? ", " : "") + kPoint;
    return s + "]}}";
}

}  // namespace

// ---------------------------------------------------------------------------

TEST_CASE("parse_model rejects text that is not JSON") {
    check_cases({
        {"trailing comma", "{\n  \"root\": {\n    \"prim\": \"point\",\n  }\n}",
         "invalid JSON: parse error at line 4, column 3: syntax error while parsing object key",
         Match::prefix},
        {"truncated document", R"({"root": )",
         "invalid JSON: parse error at line 1, column 10: syntax error while parsing value - unexpected end of "
         "input",
         Match::prefix},
        {"NaN is not a JSON literal", R"({"root": {"prim": "point", "center": [0, NaN, 0], "radius": 1}})",
         "invalid JSON: parse error at line 1, column 42: syntax error while parsing value - invalid literal",
         Match::prefix},
        {"empty file", "",
         "invalid JSON: parse error at line 1, column 1: syntax error while parsing value - unexpected end of "
         "input",
         Match::prefix},
    });
}

TEST_CASE("parse_model rejects a document that is not a model") {
    check_cases({
        {"top level is an array", "[1, 2, 3]", "expected a JSON object at the top level, got [1,2,3]"},
        {"top level is a string", R"("pear")", R"(expected a JSON object at the top level, got "pear")"},
        {"missing root", R"({"name": "pear", "iso": 0.5})",
         R"(missing key "root" (expected the BlobTree's root node))"},
        {"root is not an object", R"({"root": [1, 2]})",
         R"(root: expected a node object with "prim" or "op", got [1,2])"},
        {"node with neither prim nor op", R"({"root": {"radius": 1}})",
         R"(root: expected a node with "prim" or "op")"},
        {"node with both prim and op", R"({"root": {"prim": "point", "op": "blend"}})",
         R"(root: expected either "prim" or "op", not both)"},
    });
}

TEST_CASE("parse_model rejects values of the wrong type or shape") {
    check_cases({
        {"string where a number is expected",
         with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": "1"})"),
         R"(root.radius: expected a positive number, got "1")"},
        {"number where an array is expected", with_root(R"({"prim": "point", "center": 5, "radius": 1})"),
         "root.center: expected an array of 3 numbers, got 5"},
        {"array of the wrong length", with_root(R"({"prim": "point", "center": [0, 0], "radius": 1})"),
         "root.center: expected an array of 3 numbers, got [0,0]"},
        {"array holding a string",
         with_root(R"({"op": "blend", "children": [)" + kPoint +
                   R"(, {"prim": "line", "a": [0, "1", 0], "b": [1, 0, 0], "radius": 1}]})"),
         R"(root.children[1].a: expected an array of 3 numbers, got [0,"1",0])"},
        {"attr that is not a string", with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 1, "attr": 5})"),
         "root.attr: expected a string, got 5"},
        {"op that is not a string", with_root(R"({"op": 3, "children": [)" + kPoint + "]}"),
         "root.op: expected a string, got 3"},
        {"children that is an object", with_root(R"({"op": "union", "children": {}})"),
         "root.children: expected a non-empty array of nodes, got {}"},
        {"child that is a number", with_root(R"({"op": "blend", "children": [3]})"),
         R"(root.children[0]: expected a node object with "prim" or "op", got 3)"},
        {"name that is not a string", R"({"name": 7, "root": )" + kPoint + "}",
         "name: expected a string, got 7"},
    });
}

TEST_CASE("parse_model rejects numbers out of range") {
    check_cases({
        {"negative radius",
         with_root(R"({"op": "blend", "children": [)" + kPoint +
                   R"(, {"prim": "point", "center": [1, 0, 0], "radius": -1}]})"),
         "root.children[1].radius: expected a positive number, got -1"},
        {"zero radius", with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 0})"),
         "root.radius: expected a positive number, got 0"},
        {"zero weight", with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 1, "weight": 0})"),
         "root.weight: expected a finite non-zero number, got 0"},
        {"zero iso", R"({"iso": 0, "root": )" + kPoint + "}", "iso: expected a positive number, got 0"},
        {"zero ricci n", with_root(R"({"op": "ricci", "n": 0, "children": [)" + kPoint + "]}"),
         "root.n: expected a positive number, got 0"},
        {"zero ring",
         with_root(R"({"prim": "circle", "center": [0, 0, 0], "normal": [0, 1, 0], "ring": 0, "radius": 1})"),
         "root.ring: expected a positive number, got 0"},
        {"zero transform scale",
         with_root(R"({"op": "transform", "scale": 0, "child": )" + kPoint + "}"),
         "root.scale: expected a positive number, got 0"},
    });
}

// nlohmann::json does not turn 1e999 into infinity: its parser stops with
// out_of_range error 406. The loader turns that into a ModelError like any
// other invalid JSON, and the CLI exits 2 with the file name.
TEST_CASE("parse_model rejects a number that overflows to infinity") {
    const std::vector<std::pair<std::string, std::string>> cases = {
        {with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 1e999})"),
         "invalid JSON: number overflow parsing '1e999' (numbers must be finite)"},
        {with_root(R"({"prim": "point", "center": [0, -1e999, 0], "radius": 1})"),
         "invalid JSON: number overflow parsing '-1e999' (numbers must be finite)"},
    };
    for (const auto& [text, message] : cases) {
        DYNAMIC_SECTION(message) {
            CHECK_THROWS_AS(field::parse_model(text), ModelError);
            CHECK_THROWS_WITH(field::parse_model(text), message);
            check_cli(write_file("overflow.json", text), message);
        }
    }
}

TEST_CASE("parse_model rejects lengths outside the supported range") {
    CHECK_THROWS_WITH(field::parse_model(with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 1e20})")),
                      "root.radius: expected a length between 1e-06 and 1e+06, got 1e+20");
    CHECK_THROWS_WITH(field::parse_model(with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 1e-200})")),
                      "root.radius: expected a length between 1e-06 and 1e+06, got 1e-200");
    CHECK_THROWS_WITH(field::parse_model(with_root(R"({"prim": "point", "center": [0, 2e6, 0], "radius": 1})")),
                      "root.center[1]: expected a finite number within +-1e+06, got 2000000.0");
}

TEST_CASE("parse_model rejects degenerate geometry") {
    check_cases({
        {"zero circle normal",
         with_root(R"({"prim": "circle", "center": [0, 0, 0], "normal": [0, 0, 0], "ring": 1, "radius": 1})"),
         "root.normal: expected a non-zero vector, got [0,0,0]"},
        {"zero disc normal",
         with_root(R"({"prim": "disc", "center": [0, 0, 0], "normal": [0, 0, 0], "disc_radius": 1, "radius": 1})"),
         "root.normal: expected a non-zero vector, got [0,0,0]"},
        {"parallel rect u and v",
         with_root(R"({"prim": "rect", "center": [0, 0, 0], "u": [1, 0, 0], "v": [2, 0, 0], "radius": 1})"),
         "root.v: expected a vector not parallel to u, got [2,0,0]"},
        {"zero rect u",
         with_root(R"({"prim": "rect", "center": [0, 0, 0], "u": [0, 0, 0], "v": [0, 1, 0], "radius": 1})"),
         "root.u: expected a non-zero vector, got [0,0,0]"},
    });
}

TEST_CASE("parse_model rejects unknown node kinds") {
    check_cases({
        {"unknown prim", with_root(R"({"prim": "cube", "center": [0, 0, 0], "radius": 1})"),
         R"(root.prim: expected one of point, line, circle, disc, rect, got "cube")"},
        {"unknown op", with_root(R"({"op": "smooth", "children": [)" + kPoint + "]}"),
         "root.op: expected one of blend, union, intersection, difference, ricci, transform, twist, taper, bend, "
         R"(got "smooth")"},
    });
}

TEST_CASE("parse_model rejects missing required fields") {
    check_cases({
        {"point without center", with_root(R"({"prim": "point", "radius": 1})"),
         R"(root: missing key "center" (expected an array of 3 numbers))"},
        {"point without radius", with_root(R"({"prim": "point", "center": [0, 0, 0]})"),
         R"(root: missing key "radius" (expected a positive number))"},
        {"line without b", with_root(R"({"prim": "line", "a": [0, 0, 0], "radius": 1})"),
         R"(root: missing key "b" (expected an array of 3 numbers))"},
        {"disc without disc_radius",
         with_root(R"({"prim": "disc", "center": [0, 0, 0], "normal": [0, 0, 1], "radius": 1})"),
         R"(root: missing key "disc_radius" (expected a positive number))"},
        {"ricci without n", with_root(R"({"op": "ricci", "children": [)" + kPoint + "]}"),
         R"(root: missing key "n" (expected a positive number))"},
        {"operator without children", with_root(R"({"op": "blend"})"),
         R"(root: missing key "children" (expected a non-empty array of nodes))"},
        {"empty children", with_root(R"({"op": "union", "children": []})"),
         "root.children: expected a non-empty array of nodes, got []"},
        {"twist without rate", with_root(R"({"op": "twist", "axis": "y", "child": )" + kPoint + "}"),
         R"(root: missing key "rate" (expected a number))"},
        {"light without position", R"({"root": )" + kPoint + R"(, "lights": [{"pos": [1, 2, 3]}]})",
         R"(lights[0]: missing key "position" (expected an array of 3 numbers))"},
    });
}

TEST_CASE("parse_model rejects malformed warps") {
    check_cases({
        {"warp with children instead of child",
         with_root(R"({"op": "twist", "axis": "y", "rate": 1, "children": [)" + kPoint + "]}"),
         R"(root: a twist takes one "child" object, not "children")"},
        {"bad axis", with_root(R"({"op": "twist", "axis": "w", "rate": 1, "child": )" + kPoint + "}"),
         R"(root.axis: expected "x", "y" or "z", got "w")"},
        {"axis that is a number", with_root(R"({"op": "bend", "axis": 1, "rate": 0.1, "child": )" + kPoint + "}"),
         R"(root.axis: expected "x", "y" or "z", got 1)"},
        // The point's support spans y in [-1, 1]: the scale 1 - y reaches 0.
        {"taper out of its domain", with_root(R"({"op": "taper", "axis": "y", "rate": -1, "child": )" + kPoint + "}"),
         "root.rate: expected a rate whose scale 1 + rate*t stays above 0.1 over the child's bounds, got scale 0"},
        // The line's support spans x in [-2.5, 2.5]: the bend turns 2 * 2.5 radians.
        {"bend out of its domain",
         with_root(R"({"op": "bend", "axis": "x", "rate": 2, "child": )"
                   R"({"prim": "line", "a": [-2, 0, 0], "b": [2, 0, 0], "radius": 0.5}})"),
         "root.rate: expected a rate that bends the child's bounds by less than 0.95*pi radians, got a bend of 5 radians"},
    });
}

TEST_CASE("parse_model rejects bad cameras") {
    check_cases({
        {"eye equal to target",
         R"({"root": )" + kPoint + R"(, "camera": {"eye": [1, 1, 1], "target": [1, 1, 1]}})",
         R"(camera: expected "eye" and "target" to differ)"},
        {"fov of 200 degrees", R"({"root": )" + kPoint + R"(, "camera": {"fov_deg": 200}})",
         "camera.fov_deg: expected a number in (0, 180), got 200"},
        {"fractional width", R"({"root": )" + kPoint + R"(, "camera": {"width": 800.5}})",
         "camera.width: expected an integer in [1, 16384], got 800.5"},
        {"up along the view direction", R"({"root": )" + kPoint + R"(, "camera": {"eye": [0, 5, 0]}})",
         "camera.up: expected a vector not parallel to the view direction"},
        {"camera that is not an object", R"({"root": )" + kPoint + R"(, "camera": [0, 0, 6]})",
         "camera: expected an object, got [0,0,6]"},
    });
}

TEST_CASE("parse_model rejects trees deeper than the depth limit") {
    SECTION("100 000 levels fail fast, before any deep recursion") {
        const std::string text = nested_blends(100'000);
        const Case c{"", text, "invalid JSON: nesting deeper than 520 levels (the limit for 256 BlobTree levels)"};
        check_message(model_error(text), c);
        check_cli(write_file("deep.json", text), c.message);
    }
    SECTION("100 000 nested warps fail the same way") {
        std::string text = R"({"root": )";
        for (int i = 1; i < 100'000; ++i) text += R"({"op": "twist", "axis": "y", "rate": 0.1, "child": )";
        text += kPoint + std::string(100'000 - 1, '}') + "}";
        const Case c{"", text, "invalid JSON: nesting deeper than 520 levels (the limit for 256 BlobTree levels)"};
        check_message(model_error(text), c);
        check_cli(write_file("deep_warps.json", text), c.message);
    }
    SECTION("256 levels load, 257 fail at the deepest node") {
        const auto loaded = field::parse_model(nested_blends(256));
        CHECK(loaded.model.tree.depth() == 256);
        CHECK(loaded.warnings.empty());
        const std::string what = model_error(nested_blends(257));
        CHECK(what.find('\n') == std::string::npos);
        CHECK(what.size() < 300);  // the 257-level path is shortened
        CHECK_THAT(what, Catch::Matchers::StartsWith("root.children[0].children[0]"));
        CHECK_THAT(what, Catch::Matchers::EndsWith("children[0]: nesting deeper than 256 levels (the depth limit)"));
        check_cli(write_file("deep257.json", nested_blends(257)), ": nesting deeper than 256 levels (the depth limit)");
    }
    SECTION("a smaller limit, in the library and as --max-depth") {
        const Case c{"", nested_blends(5),
                     "root.children[0].children[0].children[0].children[0]: nesting deeper than 4 levels (the depth "
                     "limit)"};
        check_rejected(c, LoadLimits{.max_depth = 4}, "--max-depth 4");
        CHECK_NOTHROW(field::parse_model(nested_blends(4), LoadLimits{.max_depth = 4}));
    }
}

TEST_CASE("parse_model rejects trees with more nodes than the node limit") {
    const LoadLimits limits{.max_nodes = 100};
    SECTION("101 nodes") {
        check_rejected({"", wide_blend(100), "root: more than 100 nodes (the node limit)"}, limits, "--max-nodes 100");
    }
    SECTION("a children array longer than the limit fails before it is read") {
        check_rejected({"", wide_blend(101), "root.children: more than 100 nodes (the node limit)"}, limits,
                       "--max-nodes 100");
    }
    SECTION("100 nodes load") {
        const auto loaded = field::parse_model(wide_blend(99), limits);
        CHECK(loaded.model.tree.nodes.size() == 100);
        const CliRun r = run_info(write_file("n100.json", wide_blend(99)), "--max-nodes 100");
        CHECK(r.status == 0);
        CHECK(r.err.empty());
    }
}

TEST_CASE("load_model_file rejects a file that does not exist") {
    const fs::path missing = scratch() / "no-such-model.json";
    const std::string message = "cannot read file: no such regular file";
    SECTION("missing file") {
        CHECK_THROWS_MATCHES(field::load_model_file(missing.string()), ModelError, Catch::Matchers::Message(message));
        check_cli(missing, message);
    }
    SECTION("a directory") {
        CHECK_THROWS_MATCHES(field::load_model_file(scratch().string()), ModelError,
                             Catch::Matchers::Message(message));
        check_cli(scratch(), message);
    }
}

TEST_CASE("parse_model warns about unknown keys and loads the rest") {
    const std::string text = R"({
  "name": "warned",
  "colour": "red",
  "root": {
    "op": "blend",
    "children": [
      {"prim": "point", "center": [0, 0, 0], "radius": 1, "colour": "red"},
      {"prim": "point", "center": [1, 0, 0], "radius": 1, "n": 3}
    ]
  },
  "camera": {"eye": [0, 0, 6], "zoom": 2},
  "lights": [{"position": [4, 6, 6], "intensity": 1}]
})";
    const std::set<std::string> expected = {
        "colour: unknown key, ignored",
        "root.children[0].colour: unknown key, ignored",
        "root.children[1].n: unknown key, ignored",
        "camera.zoom: unknown key, ignored",
        "lights[0].intensity: unknown key, ignored",
    };
    field::LoadResult loaded;
    REQUIRE_NOTHROW(loaded = field::parse_model(text));
    CHECK(loaded.model.tree.nodes.size() == 3);
    CHECK(std::set<std::string>(loaded.warnings.begin(), loaded.warnings.end()) == expected);
    CHECK(loaded.warnings.size() == expected.size());

    const fs::path file = write_file("warned.json", text);
    const CliRun r = run_info(file);
    CHECK(r.status == 0);
    CHECK_THAT(r.out, Catch::Matchers::Contains("model: warned"));
    REQUIRE(r.err.size() == expected.size());
    for (const std::string& w : expected) {
        CAPTURE(w);
        bool found = false;
        for (const std::string& line : r.err)
            found = found || (line.rfind("smarticles: warning: ", 0) == 0 &&
                              line.find(file.string()) != std::string::npos && line.find(w) != std::string::npos);
        CHECK(found);
    }
}

TEST_CASE("parse_model applies defaults") {
    const auto loaded = field::parse_model(with_root(kPoint), {}, "fallback");
    const field::Model& m = loaded.model;
    CHECK(loaded.warnings.empty());
    CHECK(m.name == "fallback");
    CHECK(m.iso == 0.5);
    REQUIRE(m.tree.nodes.size() == 1);
    const field::Node& n = m.tree.nodes[m.tree.root];
    CHECK(n.kind == field::NodeKind::point);
    CHECK(n.prim.weight == 1.0);
    CHECK(n.attr.empty());

    SECTION("default camera frames the bounds from +z") {
        CHECK_FALSE(m.camera_given);
        const field::Camera expected = field::default_camera(field::node_bounds(m.tree)[m.tree.root]);
        CHECK(m.camera.eye == expected.eye);
        CHECK(m.camera.target == expected.target);
        CHECK(m.camera.target == glm::dvec3(0.0));
        CHECK(m.camera.eye.x == 0.0);
        CHECK(m.camera.eye.y == 0.0);
        CHECK(m.camera.eye.z > 1.0);  // outside the support of radius 1
        CHECK(m.camera.up == glm::dvec3(0.0, 1.0, 0.0));
        CHECK(m.camera.fov_deg == 35.0);
        CHECK(m.camera.width == 800);
        CHECK(m.camera.height == 800);
        CHECK_FALSE(m.camera.orthographic);
    }
    SECTION("one default light above-right of the eye") {
        REQUIRE(m.lights.size() == 1);
        CHECK(m.lights[0].position == field::default_light(m.camera).position);
        CHECK(m.lights[0].position.x > m.camera.eye.x);
        CHECK(m.lights[0].position.y > m.camera.eye.y);
    }
    SECTION("a partial camera keeps the other defaults") {
        const auto partial = field::parse_model(R"({"root": )" + kPoint + R"(, "camera": {"fov_deg": 50}})");
        CHECK(partial.model.camera_given);
        CHECK(partial.model.camera.fov_deg == 50.0);
        CHECK(partial.model.camera.eye == m.camera.eye);
        CHECK(partial.model.camera.width == 800);
        CHECK(partial.model.lights.size() == 1);
    }
    SECTION("the file name is the default name") {
        const auto from_file = field::load_model_file(write_file("unnamed_model.json", with_root(kPoint)).string());
        CHECK(from_file.model.name == "unnamed_model");
    }
}

TEST_CASE("models/*.json load with no warnings") {
    const fs::path dir = fs::path(SMARTICLES_SOURCE_DIR) / "models";
    REQUIRE(fs::is_directory(dir));
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(dir))
        if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    REQUIRE(files.size() >= 5);

    std::set<field::NodeKind> kinds;
    for (const fs::path& file : files) {
        DYNAMIC_SECTION(file.filename().string()) {
            field::LoadResult loaded;
            REQUIRE_NOTHROW(loaded = field::load_model_file(file.string()));
            CHECK(loaded.warnings.empty());
            CHECK(loaded.model.name == file.stem().string());
            CHECK(loaded.model.camera_given);
            CHECK_FALSE(loaded.model.lights.empty());
            const field::Field f(loaded.model);
            CHECK_FALSE(f.bounds().empty());

            const CliRun r = run_info(file);
            CHECK(r.status == 0);
            CHECK(r.err.empty());
            CHECK_THAT(r.out, Catch::Matchers::Contains("model: " + loaded.model.name));
        }
        for (const auto& n : field::load_model_file(file.string()).model.tree.nodes) kinds.insert(n.kind);
    }
    // Between them the models use every node type of SPEC §2.
    for (int k = 0; k <= static_cast<int>(field::NodeKind::bend); ++k) {
        const auto kind = static_cast<field::NodeKind>(k);
        CAPTURE(field::to_string(kind));
        CHECK(kinds.count(kind) == 1);
    }
}

TEST_CASE("models/pear.json: the stalk joins the body and the bite cuts into it") {
    const auto loaded = field::load_model_file(std::string(SMARTICLES_SOURCE_DIR) + "/models/pear.json");
    const field::Field f(loaded.model);
    field::Evaluator ev(f);
    const double iso = f.iso();
    // Up the axis from the body's centre to the stalk's tip, all inside.
    for (double y = -0.35; y <= 1.85; y += 0.01) {
        CAPTURE(y);
        REQUIRE(ev.value({0.12 * std::max(0.0, (y - 1.2) / 0.7), y, 0.0}) > iso);
    }
    CHECK(ev.attribute({0.1, 1.8, 0.0}).label == "stalk");
    // The stalk is thin: its width well under the top's.
    CHECK(ev.value({0.4, 1.7, 0.0}) < iso);
    // Without the bite the body would hold this point; with it, it is outside.
    CHECK(ev.value({0.75, -0.3, 0.4}) < iso);
    CHECK(ev.value({-0.75, -0.3, -0.4}) > iso);
    CHECK(ev.attribute({0.75, -0.3, 0.4}).label == "bite");
}

// ---------------------------------------------------------------------------
// Hostile input: deep and wide trees, huge limits, duplicate keys, bytes that
// must not reach a terminal, numbers whose effect is degenerate.

namespace {

template <typename F>
double seconds_of(F&& f) {
    const auto start = std::chrono::steady_clock::now();
    f();
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Every byte of a message a terminal shows as text: no control bytes.
bool printable_line(const std::string& s) {
    for (const char c : s)
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) return false;
    return true;
}

}  // namespace

TEST_CASE("parse_model reads deep trees under a raised depth limit without recursion") {
    SECTION("100 000 nested blends") {
        const std::string text = nested_blends(100'000);
        field::LoadResult loaded;
        const double s = seconds_of([&] { loaded = field::parse_model(text, LoadLimits{.max_depth = 100'000}); });
        CAPTURE(s);
        CHECK(loaded.model.tree.nodes.size() == 100'000);
        CHECK(loaded.model.tree.depth() == 100'000);
        // The paths kept for messages stay short whatever the depth.
        std::size_t longest = 0;
        for (const auto& n : loaded.model.tree.nodes) longest = std::max(longest, n.path.size());
        CHECK(longest <= 160);
        CHECK(loaded.model.tree.nodes.front().path.find("...") != std::string::npos);
        // One level fewer allowed: the deepest node is named.
        const std::string what = model_error(text, LoadLimits{.max_depth = 99'999});
        CHECK(what.size() < 260);
        CHECK_THAT(what, Catch::Matchers::EndsWith("children[0]: nesting deeper than 99999 levels (the depth limit)"));
    }
    SECTION("20 000 nested transforms and the CLI's --max-depth") {
        std::string text = R"({"root": )";
        for (int i = 1; i < 20'000; ++i) text += R"({"op": "transform", "translate": [1e-4, 0, 0], "child": )";
        text += kPoint + std::string(20'000 - 1, '}') + "}";
        const auto loaded = field::parse_model(text, LoadLimits{.max_depth = 20'000});
        CHECK(loaded.model.tree.depth() == 20'000);
        const field::Field f(loaded.model);
        CHECK(f.primitive_count() == 1);
        const fs::path file = write_file("deep_transforms.json", text);
        const CliRun r = run_info(file, "--max-depth 20000");
        CHECK(r.status == 0);
        CHECK(r.err.empty());
        CHECK_THAT(r.out, Catch::Matchers::Contains("depth: 20000"));
    }
}

TEST_CASE("limits beyond what the loader can represent are clamped, not wrapped") {
    const std::string text = nested_blends(300);
    SECTION("in the library") {
        constexpr std::size_t kMax = std::numeric_limits<std::size_t>::max();
        const auto loaded = field::parse_model(text, LoadLimits{.max_depth = kMax, .max_nodes = kMax});
        CHECK(loaded.model.tree.depth() == 300);
        CHECK_NOTHROW(field::parse_model(text, LoadLimits{.max_depth = kMax / 2 + 1}));
    }
    SECTION("through the CLI, which takes depths up to 1 000 000 and names its range otherwise") {
        const fs::path file = write_file("deep300.json", text);
        const CliRun ok = run_info(file, "--max-depth 1000000");
        CHECK(ok.status == 0);
        CHECK_THAT(ok.out, Catch::Matchers::Contains("depth: 300"));
        for (const char* limit : {"9223372036854775808", "18446744073709551615", "-1"}) {
            CAPTURE(limit);
            const CliRun r = run_info(file, std::string("--max-depth ") + limit);
            CHECK(r.status == 2);
            REQUIRE(r.err.size() == 1);
            CHECK_THAT(r.err[0], Catch::Matchers::Contains("--max-depth: expected a whole number from 1 to 1000000, got"));
        }
    }
}

TEST_CASE("parse_model takes time linear in the number of siblings") {
    // nlohmann's DOM builder with a depth callback rescans the siblings at
    // the end of every object: 100 000 children took seconds, a million
    // minutes.
    const std::string text = wide_blend(300'000);
    field::LoadResult loaded;
    const double s = seconds_of([&] { loaded = field::parse_model(text); });
    CAPTURE(s);
    CHECK(loaded.model.tree.nodes.size() == 300'001);
}

TEST_CASE("parse_model rejects duplicate keys, naming the path") {
    std::string many = R"({"root": {"prim": "point", "center": [0, 0, 0], "radius": 1)";
    for (int i = 0; i < 40; ++i) many += ", \"k" + std::to_string(i) + "\": 0";
    many += R"(, "k17": 1}})";
    check_cases({
        {"at the top level", R"({"iso": 0.5, "iso": 0.6, "root": )" + kPoint + "}",
         "iso: duplicate key (expected each key once per object)"},
        {"in a node", with_root(R"({"op": "blend", "children": [)" + kPoint +
                                R"(, {"prim": "point", "center": [1, 0, 0], "radius": 1, "radius": 2}]})"),
         "root.children[1].radius: duplicate key (expected each key once per object)"},
        {"in the camera", R"({"root": )" + kPoint + R"(, "camera": {"eye": [0, 0, 5], "eye": [0, 0, 6]}})",
         "camera.eye: duplicate key (expected each key once per object)"},
        {"in a light", R"({"root": )" + kPoint + R"(, "lights": [{"position": [1, 2, 3], "position": [1, 2, 3]}]})",
         "lights[0].position: duplicate key (expected each key once per object)"},
        {"among many unknown keys", many, "root.k17: duplicate key (expected each key once per object)"},
    });
}

TEST_CASE("bytes from the file are escaped in messages and warnings") {
    SECTION("invalid UTF-8 in the JSON text") {
        const std::string text = "{\"name\": \"\xff\xfe\", \"root\": " + kPoint + "}";
        const std::string what = model_error(text);
        CHECK(printable_line(what));
        CHECK_THAT(what, Catch::Matchers::StartsWith("invalid JSON: parse error at line 1, column 11"));
        CHECK_THAT(what, Catch::Matchers::Contains("ill-formed UTF-8 byte; last read: '\"\\xff'"));
        check_cli(write_file("bad_utf8.json", text), "last read: '\"\\xff'");
    }
    SECTION("a raw control character and an escape sequence outside strings") {
        const std::string text = "{\"root\": \x1b[2J}";
        const std::string what = model_error(text);
        CHECK(printable_line(what));
        CHECK_THAT(what, Catch::Matchers::Contains("last read: '\"root\": <U+001B>'"));
    }
    SECTION("an unknown key holding an escape sequence is warned about escaped") {
        const auto loaded = field::parse_model(
            R"({"root": {"prim": "point", "center": [0, 0, 0], "radius": 1, "\u001b[31mred\u0085": 1}})");
        REQUIRE(loaded.warnings.size() == 1);
        CHECK(loaded.warnings[0] == "root.\\x1b[31mred\\u0085: unknown key, ignored");
        const CliRun r = run_info(write_file("escape_key.json", R"({"root": {"prim": "point", "center": [0, 0, 0], )"
                                                                R"("radius": 1, "\u001b[31mred": 1}})"));
        CHECK(r.status == 0);
        REQUIRE(r.err.size() == 1);
        CHECK(printable_line(r.err[0]));
    }
    SECTION("names and labels with control characters are refused") {
        check_cases({
            {"attr", with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 1, "attr": "a\u001b[2J"})"),
             R"(root.attr: expected a string without control characters, got "a\u001b[2J")"},
            {"name with a C1 control", R"({"name": "x\u009by", "root": )" + kPoint + "}",
             "name: expected a string without control characters, got \"x\\u009by\""},
        });
    }
    SECTION("printable keeps valid UTF-8 and escapes the rest") {
        CHECK(field::printable("poire \xc3\xa9t\xc3\xa9") == "poire \xc3\xa9t\xc3\xa9");
        CHECK(field::printable(std::string("a\0b\x7f\n", 5)) == "a\\x00b\\x7f\\x0a");
        CHECK(field::printable("\xc0\xaf \xed\xa0\x80 \xf4\x90\x80\x80") ==
              "\\xc0\\xaf \\xed\\xa0\\x80 \\xf4\\x90\\x80\\x80");  // overlong, surrogate, > U+10FFFF
        CHECK(field::printable("\xc2\x9b") == "\\u009b");
        CHECK(field::printable("\xe2\x82") == "\\xe2\\x82");  // truncated sequence
    }
}

TEST_CASE("parse_model rejects numbers whose effect is degenerate") {
    const std::string two_points = R"({"op": "blend", "children": [{"prim": "point", "center": [-0.5, 0, 0], "radius": 1},
                                      {"prim": "point", "center": [0.5, 0, 0], "radius": 1}]})";
    check_cases({
        {"a transform scale whose bounds would overflow",
         with_root(R"({"op": "transform", "scale": 1e155, "child": )" + kPoint + "}"),
         "root.scale: expected a scale between 1e-06 and 1e+06, got 1e+155"},
        {"nested transforms whose bounds leave the supported range",
         with_root(R"({"op": "transform", "scale": 1000, "child": {"op": "transform", "scale": 1e5, "child": )" +
                   kPoint + "}}"),
         "root: expected a transform whose image of the child's bounds stays within +-1e+07, got bounds out to "
         "1e+08"},
        {"nested transforms that shrink a primitive below the smallest length",
         with_root(R"({"op": "transform", "scale": 1e-4, "child": {"op": "transform", "scale": 1e-4, "child": )" +
                   kPoint + "}}"),
         "root.child.child.radius: expected a radius of at least 1e-06 in the model's frame, got 1e-08 after the "
         "transforms' scales"},
        {"a blend weight of 1e308",
         with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 1, "weight": 1e308})"),
         "root.weight: expected a weight of magnitude between 1e-06 and 1e+06, got 1e+308"},
        {"a tiny weight", with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 1, "weight": -1e-9})"),
         "root.weight: expected a weight of magnitude between 1e-06 and 1e+06, got -1e-09"},
        {"a ricci exponent that overflows", with_root(R"({"op": "ricci", "n": 0.01, "children": [)" + kPoint + "]}"),
         "root.n: expected an exponent of at least 0.05 (smaller ones overflow the blend), got 0.01"},
        {"iso equal to the field's maximum", R"({"iso": 1, "root": )" + kPoint + "}",
         "iso: expected a number below 1, the most the field can reach, got 1 (there would be no surface)"},
        {"iso of 1e-9", R"({"iso": 1e-9, "root": )" + kPoint + "}",
         "iso: expected a number of at least 1e-07 (1e-07 times the largest primitive weight), got 1e-09 (the field "
         "is too flat there to find the surface)"},
        {"iso of 1e9", R"({"iso": 1e9, "root": )" + two_points + "}",
         "iso: expected a number below 2, the most the field can reach, got 1e+09 (there would be no surface)"},
        {"only negative weights",
         with_root(R"({"prim": "point", "center": [0, 0, 0], "radius": 1, "weight": -1})"),
         "iso: expected a number below 0, the most the field can reach, got 0.5 (there would be no surface)"},
        {"the difference of identical shapes",
         with_root(R"({"op": "difference", "children": [)" + two_points + ", " + two_points + "]}"),
         "root.children[1]: expected a shape other than root.children[0] (subtracting a copy of the base leaves "
         "nothing)"},
        {"a twist of 1e300 radians per unit",
         with_root(R"({"op": "twist", "axis": "y", "rate": 1e300, "child": )" + kPoint + "}"),
         "root.rate: expected a rate that turns the child's bounds by at most 1000 radians, got a turn of 1e+300 "
         "radians"},
        {"a taper that blows the bounds up",
         with_root(R"({"op": "taper", "axis": "x", "rate": 1e300, "child": )"
                   R"({"prim": "point", "center": [2, 0, 0], "radius": 1}})"),
         "root: expected a taper whose image of the child's bounds stays within +-1e+07, got bounds out to 3e+300"},
        {"a width beyond 64-bit integers", R"({"root": )" + kPoint + R"(, "camera": {"width": 18446744073709551615}})",
         "camera.width: expected an integer in [1, 16384], got 18446744073709551615"},
        {"an orthographic height of 1e300", R"({"root": )" + kPoint + R"(, "camera": {"ortho_height": 1e300}})",
         "camera.ortho_height: expected a length between 1e-06 and 1e+06, got 1e+300"},
    });
}

TEST_CASE("parse_model warns about numbers whose effect is questionable") {
    auto warnings_of = [](const std::string& text) { return field::parse_model(text).warnings; };
    const std::string two_points = R"({"op": "blend", "children": [{"prim": "point", "center": [-0.5, 0, 0], "radius": 1},
                                      {"prim": "point", "center": [0.5, 0, 0], "radius": 1}]})";
    SECTION("iso above every weight") {
        const auto w = warnings_of(R"({"iso": 1.5, "root": )" + two_points + "}");
        REQUIRE(w.size() == 1);
        CHECK(w[0] == "iso: 1.5 is not below the largest primitive weight (1): the surface is only where blended "
                      "fields add up past it, and may be empty");
        const CliRun r = run_info(write_file("iso15.json", R"({"iso": 1.5, "root": )" + two_points + "}"));
        CHECK(r.status == 0);
        REQUIRE(r.err.size() == 1);
        CHECK_THAT(r.err[0], Catch::Matchers::Contains(w[0]));
    }
    SECTION("iso near 0") {
        const auto w = warnings_of(R"({"iso": 0.001, "root": )" + kPoint + "}");
        REQUIRE(w.size() == 1);
        CHECK(w[0] == "iso: 0.001 is below 1% of the largest primitive weight (1): the surface lies where the field "
                      "flattens out at the edge of the primitives' supports, and lines there may be lost or broken up");
    }
    SECTION("primitives far apart") {
        const auto w = warnings_of(R"({"root": {"op": "union", "children": [
            {"prim": "point", "center": [-1e5, 0, 0], "radius": 1},
            {"prim": "point", "center": [1e5, 0, 0], "radius": 1}]}})");
        REQUIRE(w.size() == 1);
        CHECK(w[0] == "root.children[0]: the model spans 200002 but this primitive's support is only 2 across (1 more "
                      "are small too): below --res 27779 its surface is narrower than an eighth of a voxel and may be drawn "
                      "incompletely");
    }
    SECTION("none for the usual values") {
        CHECK(warnings_of(with_root(two_points)).empty());
        CHECK(warnings_of(R"({"iso": 0.9, "root": )" + two_points + "}").empty());
    }
}

TEST_CASE("a ricci blend with a huge exponent is a union, not zero") {
    const auto loaded = field::parse_model(with_root(R"({"op": "ricci", "n": 1e300, "children": [
        {"prim": "point", "center": [-0.3, 0, 0], "radius": 1},
        {"prim": "point", "center": [0.3, 0, 0], "radius": 1}]})"));
    CHECK(loaded.warnings.empty());
    const field::Field f(loaded.model);
    field::Evaluator ev(f);
    for (const glm::dvec3 p : {glm::dvec3(0.0), glm::dvec3(0.4, 0.1, 0.0), glm::dvec3(-0.5, 0.3, 0.2)}) {
        CAPTURE(p.x, p.y, p.z);
        auto kernel = [](double d2) { return std::pow(1.0 - d2, 3.0); };
        const double a = kernel(glm::dot(p - glm::dvec3(-0.3, 0, 0), p - glm::dvec3(-0.3, 0, 0)));
        const double b = kernel(glm::dot(p - glm::dvec3(0.3, 0, 0), p - glm::dvec3(0.3, 0, 0)));
        const field::Sample s = ev.sample(p);
        CHECK(s.value == Approx(std::max(a, b)).epsilon(1e-12));
        CHECK(std::isfinite(glm::length(s.gradient)));
    }
}

TEST_CASE("a ricci blend with a huge exponent has its operand's Hessian") {
    // One point under a Ricci blend of exponent 1e308: the blend is the
    // point's field, so its Hessian is the kernel's, −6 (1 − r²)² I +
    // 24 (1 − r²) x xᵀ, wherever the field is positive. The blend's term
    // (n − 1)/F · (Σ (f_i/F)^(n−2) ∇f_i ∇f_iᵀ − ∇F ∇Fᵀ) has a bracket of
    // exactly 0 here, and (n − 1)/F overflowed where F < 1: NaN.
    const auto loaded = field::parse_model(with_root(R"({"op": "ricci", "n": 1e308, "children": [
        {"prim": "point", "center": [0, 0, 0], "radius": 1}]})"));
    const field::Field f(loaded.model);
    field::Evaluator ev(f);
    for (const glm::dvec3 x : {glm::dvec3(0.0, 0.1, 0.0), glm::dvec3(0.45, 0.1, 0.0), glm::dvec3(0.6, -0.2, 0.3),
                               glm::dvec3(0.1, 0.2, 0.9)}) {
        CAPTURE(x.x, x.y, x.z);
        const double u = 1.0 - glm::dot(x, x);
        const glm::dmat3 want = -6.0 * u * u * glm::dmat3(1.0) + 24.0 * u * glm::outerProduct(x, x);
        const field::Curvature c = ev.curvature(x);
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) CHECK(c.hessian[i][j] == Approx(want[i][j]).margin(1e-12));
    }
}

TEST_CASE("Field refuses a tree built in code whose bounds are not finite") {
    field::Model m;
    m.tree.nodes.resize(2);
    m.tree.nodes[0].kind = field::NodeKind::point;
    m.tree.nodes[1].kind = field::NodeKind::transform;
    m.tree.nodes[1].warp.scale = 1e300;
    m.tree.nodes[1].children = {0};
    m.tree.root = 1;
    CHECK_THROWS_AS(field::Field(m), std::invalid_argument);
}

TEST_CASE("the JSON values a file may hold follow the node limit") {
    // Memory follows the limits whatever the file holds besides nodes: 32
    // values per node of the limit plus 65 536.
    std::string junk = R"({"root": )" + kPoint + R"(, "junk": [0)";
    for (int i = 0; i < 70'000; ++i) junk += ",0";
    junk += "]}";
    check_rejected({"", junk, "invalid JSON: more than 65856 values (the limit for 10 nodes)"},
                   LoadLimits{.max_nodes = 10}, "--max-nodes 10");
    const auto loaded = field::parse_model(junk);  // within the default limit: ignored with a warning
    CHECK(loaded.warnings == std::vector<std::string>{"junk: unknown key, ignored"});
}

TEST_CASE("a depth limit of 0 or 1 is honoured as given") {
    CHECK(model_error(with_root(kPoint), LoadLimits{.max_depth = 0}) ==
          "root: nesting deeper than 0 levels (the depth limit)");
    CHECK(model_error(nested_blends(2), LoadLimits{.max_depth = 1}) ==
          "root.children[0]: nesting deeper than 1 level (the depth limit)");
    CHECK_NOTHROW(field::parse_model(with_root(kPoint), LoadLimits{.max_depth = 1}));
}

TEST_CASE("at most 100 warnings are listed, the rest counted") {
    std::string text = R"({"root": {"prim": "point", "center": [0, 0, 0], "radius": 1)";
    for (int i = 0; i < 250; ++i) text += ", \"k" + std::to_string(i) + "\": 0";
    text += "}}";
    const auto loaded = field::parse_model(text);
    REQUIRE(loaded.warnings.size() == 101);
    CHECK(loaded.warnings[0] == "root.k0: unknown key, ignored");
    CHECK(loaded.warnings[99] == "root.k99: unknown key, ignored");
    CHECK(loaded.warnings[100] == "150 more warnings not shown");
}
