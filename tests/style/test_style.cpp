// Styles: the presets are the documented files, a file starts from a preset
// and changes only what it names, and a bad file names the place and what
// was expected.

#include "style/style.hpp"

#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>

using namespace smarticles;
namespace fs = std::filesystem;

namespace {

std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string error_of(const std::string& text) {
    try {
        (void)style::parse_style(text);
    } catch (const style::StyleError& e) {
        return e.what();
    }
    return "(no error)";
}

}  // namespace

TEST_CASE("the presets are the files of docs/styles, and parse") {
    const fs::path dir = fs::path(SMARTICLES_SOURCE_DIR) / "docs" / "styles";
    REQUIRE(style::preset_names() == std::vector<std::string>{"outline", "hatched", "stippled", "shaded", "concept"});
    for (const std::string& name : style::preset_names()) {
        CAPTURE(name);
        CHECK(read(dir / (name + ".json")) == style::preset_text(name));
        const style::Style s = style::preset(name);
        CHECK(s.name == name);
        CHECK(style::load_style(name).name == name);
        CHECK(style::parse_style(read(dir / (name + ".json"))).name == name);
    }
    CHECK(style::preset("outline").illustration.empty());
    const style::Style h = style::preset("hatched");
    REQUIRE(h.illustration.strokes.size() == 2);
    CHECK(h.illustration.strokes[0].direction == blackboard::StrokeDirection::principal2);
    CHECK(h.illustration.strokes[0].lighting.upper == 0.5);
    CHECK(h.illustration.strokes[1].direction == blackboard::StrokeDirection::principal1);
    CHECK(style::preset("shaded").illustration.shade_by_attr);
    const style::Style c = style::preset("concept");
    CHECK(c.illustration.strokes.size() == 2);
    CHECK(c.illustration.shade_by_attr);
}

TEST_CASE("a style file extends a preset and changes what it names") {
    const style::Style s = style::parse_style(R"({
      "extends": "hatched",
      "name": "mine",
      "background": "#fff8e0",
      "layers": {"silhouettes": {"width": 3.5, "cap": "butt"}},
      "strokes": [{"direction": "horizontal", "style": "short", "every": 3, "half": 1,
                   "lighting": {"lower": 0.1, "upper": 0.6}}],
      "shading": {"primitives": [{"attr": "wheel", "colour": "#336699", "blend": false}],
                  "lines": [{"skeleton": [0, 1, 0], "neighbourhood": 2}]}
    })");
    CHECK(s.name == "mine");
    CHECK(*s.background == "#fff8e0");
    CHECK(s.illustration.shading.background.y == Approx(0xf8 / 255.0));
    CHECK(*s.layers.at("silhouettes").width == 3.5);
    CHECK(*s.layers.at("silhouettes").cap == "butt");
    CHECK(*s.layers.at("strokes").width == 0.7);  // the preset's, kept
    REQUIRE(s.illustration.strokes.size() == 1);  // "strokes" replaces the preset's families
    const engine::StrokeFamily& f = s.illustration.strokes[0];
    CHECK(f.direction == blackboard::StrokeDirection::horizontal);
    CHECK(f.style == blackboard::StrokeStyle::short_);
    CHECK(f.every == 3);
    CHECK(f.half == 1);
    CHECK(f.lighting.lower == 0.1);
    CHECK(f.density == engine::StrokeFamily{}.density);  // unnamed: the family's default
    REQUIRE(s.illustration.shading.primitives.size() == 1);
    CHECK(s.illustration.shading.primitives[0].attr == "wheel");
    CHECK_FALSE(s.illustration.shading.primitives[0].blend);
    CHECK(s.illustration.shading.primitives[0].colour.z == Approx(0x99 / 255.0));
    REQUIRE(s.illustration.shading.lines.size() == 1);
    CHECK(s.illustration.shading.lines[0].skeleton.size() == 1);
    CHECK(s.illustration.shading.lines[0].neighbourhood == 2);
}

TEST_CASE("a bad style names the place and what was expected") {
    using Catch::Matchers::Equals;
    const std::vector<std::pair<std::string, std::string>> cases = {
        {R"([1])", "expected an object, got an array"},
        {R"({"strokes": [{"densty": 2}]})",
         "strokes[0].densty: unknown key (expected one of: name, direction, style, seeds, density, steps, step_scale, "
         "max_normal_angle_deg, curvature_sign, spacing, spacing_limit, every, half, wander, flock, lighting, "
         "silhouette_prune, principal, start, target, start2, target2, count)"},
        {R"({"strokes": [{"density": -1}]})", "strokes[0].density: expected a number from 0.0 to 100.0, got -1"},
        {R"({"strokes": [{"direction": "sideways"}]})",
         "strokes[0].direction: expected one of principal1, principal2, contour, horizontal, vertical, diagonal, "
         "wander, seek, centroid, got \"sideways\""},
        {R"({"strokes": [{"steps": 2.5}]})", "strokes[0].steps: expected a whole number from 1 to 1000, got 2.5"},
        {R"({"strokes": [{"lighting": {"lower": 0.5, "upper": 0.2}}]})",
         "strokes[0].lighting.upper: upper must not be below lower"},
        {R"({"strokes": [{"every": 3}]})", "strokes[0].half: short strokes from a path (every > 0) need half > 0"},
        {R"({"strokes": [{"direction": "seek", "start": [0, 0, 1]}]})",
         "strokes[0].target: seek strokes need a start and a target point"},
        {R"({"strokes": [{"target": [0, 0, 1]}]})",
         "strokes[0].target: only seek strokes take start, target, start2, target2 and count"},
        {R"({"strokes": [{"direction": "seek", "start": [0, 0, "a"], "target": [0, 0, 1]}]})",
         "strokes[0].start[2]: expected a finite number, got \"a\""},
        {R"({"layers": {"outlines": {}}})",
         "layers.outlines: unknown layer (expected one of: silhouettes, creases, curvature, strokes, stipples, "
         "shading, hidden, rough)"},
        {R"({"layers": {"creases": {"colour": "red"}}})", "layers.creases.colour: expected a colour \"#rrggbb\", got \"red\""},
        {R"({"layers": {"creases": {"opacity": 2}}})", "layers.creases.opacity: expected a number from 0.0 to 1.0, got 2"},
        {R"({"extends": "sketchy"})",
         "extends: expected a preset name (outline, hatched, stippled, shaded, concept), got \"sketchy\""},
        {R"({"shading": {"primitives": [{"colour": "#ffffff"}]}})",
         "shading.primitives[0]: a primitive shade names its primitive by \"attr\" or by \"point\", one of them"},
        {R"({"shading": {"lines": [{"skeleton": []}]}})",
         "shading.lines[0].skeleton: expected a point or an array of 1 to 100000 points, got an array"},
        {R"({"format": "smarticles-style/2"})", "format: expected \"smarticles-style/1\", got \"smarticles-style/2\""},
    };
    for (const auto& [text, message] : cases) {
        CAPTURE(text);
        CHECK_THAT(error_of(text), Equals(message));
    }
    CHECK_THAT(error_of("{\"strokes\": ["), Catch::Matchers::StartsWith("not valid JSON: parse error"));
    CHECK_THAT(error_of(std::string(style::kMaxStyleBytes + 1, ' ')),
               Equals("style larger than 1048576 bytes (the size limit)"));
    // The error carries the path and the expectation apart too.
    try {
        (void)style::parse_style(R"({"strokes": [{}, {"density": "x"}]})");
        FAIL("no error");
    } catch (const style::StyleError& e) {
        CHECK(e.json_path() == "strokes[1].density");
        CHECK(e.expected() == "a number from 0.0 to 100.0");
        CHECK(e.got() == "\"x\"");
    }
}

TEST_CASE("load_style reads a file, naming it in its errors") {
    const fs::path dir = fs::temp_directory_path() / "smarticles_style_test";
    fs::create_directories(dir);
    const fs::path good = dir / "good.json", bad = dir / "bad.json";
    std::ofstream(good) << R"({"extends": "stippled", "name": "dots"})";
    std::ofstream(bad) << R"({"strokes": [{"style": "smudge"}]})";
    CHECK(style::load_style(good.string()).name == "dots");
    CHECK(style::load_style(good.string()).illustration.strokes.size() == 1);
    try {
        (void)style::load_style(bad.string());
        FAIL("no error");
    } catch (const style::StyleError& e) {
        CHECK(std::string(e.what()) == bad.string() + ": strokes[0].style: expected one of long, dotted, stipple, "
                                                      "short, curved, got \"smudge\"");
        CHECK(e.json_path() == "strokes[0].style");
    }
    try {
        (void)style::load_style((dir / "missing.json").string());
        FAIL("no error");
    } catch (const style::StyleError& e) {
        CHECK(std::string(e.what()) == (dir / "missing.json").string() +
                                           ": neither a preset (outline, hatched, stippled, shaded, concept) nor a "
                                           "readable file");
    }
    fs::remove_all(dir);
}
