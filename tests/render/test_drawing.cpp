// The drawing: eight numbered layers in a fixed order whatever the flags,
// strokes by style (visible runs only, one path each, dots, stipples,
// curved strokes that bend as the surface), shading polygons, clean
// geometry, width by depth, and the SVG's page, viewBox and background.

#include "tests/render/render_util.hpp"

#include <catch2/catch.hpp>

#include <cmath>
#include <algorithm>
#include <cctype>

using namespace smarticles;
using render::LayerId;
using test::at_pixel;
using test::in_layer;
using test::line_of;
using test::parse_xml;
using test::path_data;
using test::stroke_of;

namespace {

const std::vector<std::string> kOrder = {"6-shading", "8-rough",     "7-hidden",  "5-stipples",
                                         "4-strokes", "3-curvature", "2-creases", "1-silhouettes"};

std::vector<test::OwnedLine> sample_lines() {
    using blackboard::FeatureKind;
    std::vector<test::OwnedLine> l;
    l.push_back(line_of(FeatureKind::silhouette, {at_pixel(100, 100), at_pixel(200, 100), at_pixel(300, 100)}));
    l.push_back(line_of(FeatureKind::crease, {at_pixel(100, 200), at_pixel(200, 200), at_pixel(300, 200)},
                        {true, true, false}));
    l.push_back(line_of(FeatureKind::curvature, {at_pixel(100, 300), at_pixel(200, 300)}));
    l.push_back(line_of(FeatureKind::silhouette, {at_pixel(100, 400), at_pixel(200, 400)}, {},
                        blackboard::Stage::rough));
    return l;
}

std::string svg_of(const render::Drawing& d) { return render::svg(d); }

}  // namespace

TEST_CASE("render: the eight numbered layers, in document order, whatever the flags") {
    const auto lines = sample_lines();
    const auto in = test::inputs(lines);
    for (const bool hidden : {false, true})
        for (const bool rough : {false, true})
            for (const bool page : {false, true})
                for (const bool background : {false, true}) {
                    CAPTURE(hidden, rough, page, background);
                    render::DrawingOptions o;
                    o.hidden = hidden;
                    o.rough = rough;
                    render::Drawing d = render::make_drawing(test::ortho_camera(), in, o);
                    if (page) render::fit_page(d, {210, 297}, 10);
                    if (background) d.background = "#ffffff";
                    const test::XmlElement svg = parse_xml(svg_of(d));
                    CHECK(svg.name == "svg");
                    CHECK(test::svg_layers(svg) == kOrder);
                    for (const std::string& id : kOrder) CHECK(test::svg_layer(svg, id)->at("inkscape:label") == id);
                    // 7-hidden holds the crease's hidden segment only with
                    // hidden lines asked; 8-rough the rough line only with
                    // rough lines.
                    CHECK(in_layer(svg, "7-hidden", "path").size() == (hidden ? 1u : 0u));
                    CHECK(in_layer(svg, "8-rough", "path").size() == (rough ? 1u : 0u));
                    CHECK(in_layer(svg, "1-silhouettes", "path").size() == 1);
                    CHECK(in_layer(svg, "2-creases", "path").size() == 1);
                    CHECK(in_layer(svg, "3-curvature", "path").size() == 1);
                    CHECK(svg.all("rect").size() == (background ? 1u : 0u));
                }
}

TEST_CASE("render: the page in millimetres, the viewBox in the camera's pixels") {
    const auto lines = sample_lines();
    SECTION("without a page: the image at 96 dpi") {
        const test::XmlElement svg = parse_xml(svg_of(render::make_drawing(test::ortho_camera(), test::inputs(lines), {})));
        CHECK(svg.at("width") == "211.67mm");  // 800 px × 25.4 / 96
        CHECK(svg.at("height") == "211.67mm");
        CHECK(svg.at("viewBox") == "0 0 800 800");
        CHECK(svg.all("rect").empty());
    }
    SECTION("A4: 210 × 297 mm, the image centred within 10 mm margins, the viewBox of the page's aspect") {
        render::Drawing d = render::make_drawing(test::ortho_camera(), test::inputs(lines), {});
        render::fit_page(d, *render::parse_page("A4"), 10.0);
        const test::XmlElement svg = parse_xml(svg_of(d));
        CHECK(svg.at("width") == "210mm");
        CHECK(svg.at("height") == "297mm");
        std::istringstream vb(svg.at("viewBox"));
        double x = 0, y = 0, w = 0, h = 0;
        vb >> x >> y >> w >> h;
        CHECK(w / h == Approx(210.0 / 297.0).epsilon(1e-3));
        // 190 mm of width for 800 px: a pixel is 190/800 mm.
        CHECK(w == Approx(210.0 * 800.0 / 190.0).epsilon(1e-4));
        CHECK(x == Approx(-(w - 800.0) / 2).margin(0.01));
        CHECK(y == Approx(-(h - 800.0) / 2).margin(0.01));
        // 10 mm margins left and right, more above and below.
        CHECK(-x * 190.0 / 800.0 == Approx(10.0).margin(0.01));
        CHECK(-y * 190.0 / 800.0 > 10.0);
    }
    SECTION("page names and sizes") {
        CHECK(render::parse_page("A3")->width_mm == 297.0);
        CHECK(render::parse_page("a5")->height_mm == 210.0);
        CHECK(render::parse_page("Letter")->width_mm == Approx(215.9));
        const auto land = render::parse_page("A4landscape");
        REQUIRE(land);
        CHECK(land->width_mm == 297.0);
        CHECK(land->height_mm == 210.0);
        const auto custom = render::parse_page("100x50mm");
        REQUIRE(custom);
        CHECK(custom->width_mm == 100.0);
        CHECK(custom->height_mm == 50.0);
        for (const char* bad : {"", "B5", "A4x", "100x50", "x50mm", "0x50mm", "100x50cm", "-5x50mm", "1e9x2mm"})
            CHECK_FALSE(render::parse_page(bad));
    }
    SECTION("colours") {
        CHECK(render::parse_colour("white") == "#ffffff");
        CHECK(render::parse_colour("#ABC") == "#aabbcc");
        CHECK(render::parse_colour("#102030") == "#102030");
        for (const char* bad : {"", "#12", "#1234567", "#gggggg", "whit", "102030"}) CHECK_FALSE(render::parse_colour(bad));
    }
}

TEST_CASE("render: clean geometry") {
    using blackboard::StrokeStyle;
    const field::Camera cam = test::ortho_camera();
    auto one_stroke = [&](const blackboard::Stroke& s) {
        const std::vector<blackboard::Stroke> strokes{s};
        return parse_xml(svg_of(render::make_drawing(cam, {}, strokes, {}, {}, render::DrawingStyle())));
    };
    const std::vector<glm::dvec3> pts = {at_pixel(10, 10), at_pixel(20, 15), at_pixel(30, 12), at_pixel(40, 30)};
    SECTION("repeated points are dropped: the same path as without them") {
        std::vector<glm::dvec3> doubled;
        for (const auto& p : pts) doubled.push_back(p), doubled.push_back(p), doubled.push_back(p);
        const test::XmlElement svg_a = one_stroke(stroke_of(StrokeStyle::long_, pts));
        const test::XmlElement svg_b = one_stroke(stroke_of(StrokeStyle::long_, doubled));
        const auto a = in_layer(svg_a, "4-strokes", "path");
        const auto b = in_layer(svg_b, "4-strokes", "path");
        REQUIRE(a.size() == 1);
        REQUIRE(b.size() == 1);
        CHECK(a[0]->at("d") == "M10,10 L20,15 30,12 40,30");
        CHECK(b[0]->at("d") == a[0]->at("d"));
    }
    SECTION("a segment shorter than 0.05 px is merged; the line keeps its end") {
        const std::vector<glm::dvec2> cleaned =
            render::clean_polyline({{0, 0}, {0.03, 0}, {1, 0}, {1.02, 0}, {1.04, 0}, {2, 0}, {2.01, 0}});
        CHECK(cleaned == std::vector<glm::dvec2>{{0, 0}, {1, 0}, {2.01, 0}});
    }
    SECTION("a polyline shorter than 0.5 px in total is dropped") {
        CHECK(render::clean_polyline({{0, 0}, {0.2, 0}, {0.4, 0}}).empty());
        CHECK(render::clean_polyline({{0, 0}, {0.3, 0}, {0.6, 0}}).size() == 3);
        const std::vector<test::OwnedLine> tiny{
            line_of(blackboard::FeatureKind::silhouette, {at_pixel(100, 100), at_pixel(100.2, 100), at_pixel(100.4, 100)})};
        const auto svg = parse_xml(svg_of(render::make_drawing(cam, test::inputs(tiny), {})));
        CHECK(in_layer(svg, "1-silhouettes", "path").empty());
    }
    SECTION("coordinates have at most two decimals") {
        const std::vector<test::OwnedLine> l{line_of(blackboard::FeatureKind::crease,
                                                     {at_pixel(100.123456, 100.98765), at_pixel(200.55555, 100.0049),
                                                      at_pixel(-3.14159, 7.77777)})};
        const auto svg = parse_xml(svg_of(render::make_drawing(cam, test::inputs(l), {})));
        const auto paths = in_layer(svg, "2-creases", "path");
        REQUIRE(paths.size() == 1);
        CHECK(paths[0]->at("d") == "M100.12,100.99 L200.56,100 -3.14,7.78");
        // Nowhere in the document a number with three decimals or more.
        const std::string text = svg_of(render::make_drawing(cam, test::inputs(l), {}));
        std::size_t longest = 0;
        for (std::size_t i = 0; i < text.size(); ++i) {
            if (text[i] != '.' || i == 0 || !std::isdigit(static_cast<unsigned char>(text[i - 1]))) continue;
            std::size_t n = 0;
            while (i + 1 + n < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1 + n]))) ++n;
            longest = std::max(longest, n);
        }
        CHECK(longest == 2);
    }
}

TEST_CASE("render: strokes by style, visible runs only") {
    using blackboard::StrokeStyle;
    const field::Camera cam = test::ortho_camera();
    auto draw = [&](const std::vector<blackboard::Stroke>& strokes, const render::DrawingStyle& style = {}) {
        return parse_xml(svg_of(render::make_drawing(cam, {}, strokes, {}, {}, style)));
    };
    SECTION("long and short strokes: one <path> per stroke in 4-strokes") {
        std::vector<blackboard::Stroke> strokes;
        for (int i = 0; i < 5; ++i)
            strokes.push_back(stroke_of(i % 2 ? StrokeStyle::short_ : StrokeStyle::long_,
                                        {at_pixel(10, 10 + 20 * i), at_pixel(50, 10 + 20 * i), at_pixel(90, 12 + 20 * i)}));
        const auto svg = draw(strokes);
        const auto paths = in_layer(svg, "4-strokes", "path");
        REQUIRE(paths.size() == 5);
        for (int i = 0; i < 5; ++i) CHECK(path_data(paths[i]->at("d")).subpaths.size() == 1);
        CHECK(in_layer(svg, "5-stipples", "circle").empty());
    }
    SECTION("invisible points are absent: a hidden middle splits the path, a hidden stroke has none") {
        const std::vector<blackboard::Stroke> strokes{
            stroke_of(StrokeStyle::long_,
                      {at_pixel(10, 10), at_pixel(20, 10), at_pixel(30, 10), at_pixel(40, 10), at_pixel(50, 10),
                       at_pixel(60, 10)},
                      {true, true, false, false, true, true}),
            stroke_of(StrokeStyle::long_, {at_pixel(10, 50), at_pixel(20, 50)}, {false, false})};
        const test::XmlElement svg = draw(strokes);
        const auto paths = in_layer(svg, "4-strokes", "path");
        REQUIRE(paths.size() == 1);
        CHECK(paths[0]->at("d") == "M10,10 L20,10 M50,10 L60,10");
    }
    SECTION("dotted strokes: dots at visible points in 4-strokes; stipples in 5-stipples") {
        const std::vector<blackboard::Stroke> strokes{
            stroke_of(StrokeStyle::dotted, {at_pixel(10, 10), at_pixel(20, 10), at_pixel(30, 10)}, {true, false, true}),
            stroke_of(StrokeStyle::stipple, {at_pixel(100, 100), at_pixel(110, 105), at_pixel(110, 105), at_pixel(120, 90)})};
        render::DrawingStyle style;
        style.dot_radius = 1.5;
        style.stipple_radius = 0.5;
        const auto svg = draw(strokes, style);
        const auto dots = in_layer(svg, "4-strokes", "circle");
        REQUIRE(dots.size() == 2);
        CHECK(dots[0]->at("cx") == "10");
        CHECK(dots[1]->at("cx") == "30");
        CHECK(dots[0]->at("r") == "1.5");
        const auto stipples = in_layer(svg, "5-stipples", "circle");
        REQUIRE(stipples.size() == 3);  // the repeated point is one stipple
        CHECK(stipples[2]->at("cx") == "120");
        CHECK(stipples[2]->at("cy") == "90");
        CHECK(stipples[0]->at("r") == "0.5");
        CHECK(in_layer(svg, "4-strokes", "path").empty());
    }
}

TEST_CASE("render: a curved stroke on a sphere bends as the surface does") {
    // A great-circle arc of the unit sphere facing the eye, seen obliquely
    // (it curves in the image), with the curvature of the sphere (1).
    field::Camera cam;  // perspective, eye at (0, 0, 6)
    const glm::dvec3 u = glm::normalize(glm::dvec3(0.0, 0.6, 1.0)), v(1.0, 0.0, 0.0);
    const double half = 0.5;
    blackboard::Stroke s;
    s.style = blackboard::StrokeStyle::curved;
    for (int i = 0; i <= 10; ++i) {
        const double t = -half + 2.0 * half * i / 10.0;
        const glm::dvec3 p = std::cos(t) * u + std::sin(t) * v;
        s.points.push_back(p);
        s.normals.push_back(p);
        s.visible.push_back(true);
    }
    s.curvature = 1.0;
    // The scalar at which the curve's middle is the surface's: 1.5 d is the
    // sagitta 1 − cos(half) with d = |g1 − g0| × scalar × curvature.
    render::DrawingStyle style;
    style.curve_scalar = (1.0 - std::cos(half)) / (1.5 * 2.0 * std::sin(half));
    const render::Projection proj(cam);
    const glm::dvec2 surface_mid = *proj.project(u), a = *proj.project(s.points.front()), b = *proj.project(s.points.back());
    const glm::dvec2 chord_mid = 0.5 * (a + b);
    REQUIRE(glm::distance(surface_mid, chord_mid) > 10.0);  // the arc does bend in the image

    auto bezier_mid = [&](const blackboard::Stroke& stroke) {
        const std::vector<blackboard::Stroke> strokes{stroke};
        const auto svg = parse_xml(svg_of(render::make_drawing(cam, {}, strokes, {}, {}, style)));
        const auto paths = in_layer(svg, "4-strokes", "path");
        REQUIRE(paths.size() == 1);
        const test::PathData pd = path_data(paths[0]->at("d"));
        REQUIRE(pd.commands == "MC");
        REQUIRE(pd.subpaths.size() == 1);
        const auto& c = pd.subpaths[0];
        REQUIRE(c.size() == 4);
        CHECK(glm::distance(c[0], a) < 0.01);  // from the stroke's first point to its last
        CHECK(glm::distance(c[3], b) < 0.01);
        return (c[0] + 3.0 * c[1] + 3.0 * c[2] + c[3]) / 8.0;
    };
    const glm::dvec2 mid = bezier_mid(s);
    CAPTURE(mid.x, mid.y, surface_mid.x, surface_mid.y, chord_mid.x, chord_mid.y);
    // On the surface point's side of the chord, and near it.
    CHECK(glm::distance(mid, surface_mid) < 0.1 * glm::distance(chord_mid, surface_mid));
    // A saddle's negative curvature bends it the other way.
    blackboard::Stroke saddle = s;
    saddle.curvature = -1.0;
    const glm::dvec2 other = bezier_mid(saddle);
    CHECK(glm::dot(other - chord_mid, surface_mid - chord_mid) < 0.0);
}

TEST_CASE("render: shading polygons in 6-shading, the mean of their corners' colours, in the given order") {
    const field::Camera cam = test::ortho_camera();
    blackboard::ShadedTriangle t1, t2;
    t1.corners = {at_pixel(10, 10), at_pixel(100, 10), at_pixel(10, 100)};
    t1.colours = {glm::dvec3(1.0, 0.0, 0.0), glm::dvec3(0.0, 1.0, 0.0), glm::dvec3(0.0, 0.0, 1.0)};
    t2.corners = {at_pixel(50, 50), at_pixel(150, 50), at_pixel(50, 150)};
    t2.colours = {glm::dvec3(1.0, 0.6, 0.2), glm::dvec3(1.0, 0.6, 0.2), glm::dvec3(0.4, 0.0, 0.8)};
    const std::vector<blackboard::ShadedTriangle> shading{t1, t2};
    render::DrawingStyle style;
    style[LayerId::shading].opacity = 0.5;
    const auto svg = parse_xml(svg_of(render::make_drawing(cam, {}, {}, shading, {}, style)));
    const auto polys = in_layer(svg, "6-shading", "path");
    REQUIRE(polys.size() == 2);
    CHECK(polys[0]->at("fill") == "#555555");  // (1/3, 1/3, 1/3) × 255 = 85
    CHECK(polys[1]->at("fill") == "#cc6666");  // (0.8, 0.4, 0.4)
    // Each polygon outlined in its own colour (no seams between
    // neighbours), the layer's opacity on the group once.
    CHECK(polys[0]->at("stroke") == "#555555");
    CHECK(polys[1]->at("stroke") == "#cc6666");
    CHECK_FALSE(polys[0]->has("fill-opacity"));
    const smarticles::test::XmlElement* layer = smarticles::test::svg_layer(svg, "6-shading");
    REQUIRE(layer != nullptr);
    CHECK(layer->at("opacity") == "0.5");
    const test::PathData pd = path_data(polys[0]->at("d"));
    CHECK(pd.closed);
    CHECK(pd.subpaths.at(0) == std::vector<glm::dvec2>{{10, 10}, {100, 10}, {10, 100}});
}

TEST_CASE("render: default weights carry meaning; width by depth within [0.5, 1.5] of the nominal") {
    const render::DrawingStyle style;
    CHECK(style[LayerId::silhouettes].width > style[LayerId::creases].width);
    CHECK(style[LayerId::creases].width > style[LayerId::curvature].width);
    CHECK(style[LayerId::creases].width > style[LayerId::strokes].width);
    CHECK(style.stipple_radius < style[LayerId::curvature].width);
    CHECK(style[LayerId::hidden].dashed);

    field::Camera cam;  // perspective: depth is distance from the eye
    using blackboard::FeatureKind;
    std::vector<test::OwnedLine> lines;
    lines.push_back(line_of(FeatureKind::silhouette, {{-0.5, 0.0, 1.0}, {0.5, 0.0, 1.0}}));    // near
    lines.push_back(line_of(FeatureKind::silhouette, {{-0.5, 0.5, 0.0}, {0.5, 0.5, 0.0}}));    // middle
    lines.push_back(line_of(FeatureKind::crease, {{-0.5, -0.5, -1.0}, {0.5, -0.5, -1.0}}));    // far
    render::DrawingStyle by_depth;
    by_depth.width_by_depth = true;
    const auto svg = parse_xml(svg_of(render::make_drawing(cam, test::inputs(lines), {}, {}, {}, by_depth)));
    const auto sil = in_layer(svg, "1-silhouettes", "path");
    const auto cre = in_layer(svg, "2-creases", "path");
    REQUIRE(sil.size() == 2);
    REQUIRE(cre.size() == 1);
    const double nominal_s = style[LayerId::silhouettes].width, nominal_c = style[LayerId::creases].width;
    CHECK(std::stod(sil[0]->at("stroke-width")) == Approx(1.5 * nominal_s).margin(0.01));
    CHECK(std::stod(sil[1]->at("stroke-width")) == Approx(1.0 * nominal_s).margin(0.01));
    CHECK(std::stod(cre[0]->at("stroke-width")) == Approx(0.5 * nominal_c).margin(0.01));
    // Without it, the layer's width alone.
    const auto plain = parse_xml(svg_of(render::make_drawing(cam, test::inputs(lines), {})));
    CHECK_FALSE(in_layer(plain, "1-silhouettes", "path")[0]->has("stroke-width"));
    CHECK(test::svg_layer(plain, "1-silhouettes")->at("stroke-width") == "2.6");
}
