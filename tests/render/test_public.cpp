// The public drawing API (include/smarticles/drawing.hpp) over the render
// module: a drawing made by hand with strokes, dots and polygons reaches
// every writer and sink whole; pages and PNG options; the drawing of a
// run has the eight layers.

#include "tests/render/xml_check.hpp"

#include <smarticles/smarticles.hpp>

#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdint>

namespace {

using namespace smarticles;

Drawing hand_made() {
    Drawing d;
    d.width = 400;
    d.height = 200;
    for (const char* id : {"6-shading", "4-strokes", "1-silhouettes"}) {
        DrawingLayer l;
        l.style.id = id;
        l.style.colour = "#112233";
        d.layers.push_back(std::move(l));
    }
    d.layers[0].style.opacity = 0.25;
    d.layers[0].polygons.push_back({{{10, 10}, {50, 10}, {10, 50}}, "#ff8000"});
    d.layers[1].strokes.push_back({{{{20, 20}, {30, 25}}, {{40, 20}, {50, 25}}}, {}});
    d.layers[1].strokes.push_back({{}, {{Vec2{60, 60}, Vec2{70, 50}, Vec2{80, 50}, Vec2{90, 60}}}});
    d.layers[1].dots.push_back({{100, 100}, 1.25});
    d.layers[2].polylines.push_back({{0, 0}, {100, 0}, {100, 100}});
    d.layers[2].width_factors.push_back(1.5);
    return d;
}

std::uint32_t be32(const std::string& s, std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(s.at(at + i));
    return v;
}

const char* kTwoSpheres = R"({"name": "two", "root": {"op": "union", "children": [
    {"prim": "point", "center": [-0.35, 0, 0], "radius": 1.0},
    {"prim": "point", "center": [0.35, 0, 0], "radius": 1.0}]}})";

}  // namespace

TEST_CASE("public drawing: strokes, dots and polygons reach the SVG and the sink") {
    const Drawing d = hand_made();
    const test::XmlElement svg = test::parse_xml(to_svg(d));
    CHECK(svg.at("width") == "105.83mm");  // 400 px at 96 dpi
    CHECK(svg.at("viewBox") == "0 0 400 200");
    CHECK(svg.all("rect").empty());
    const test::XmlElement* shading = test::svg_layer(svg, "6-shading");
    REQUIRE(shading != nullptr);
    REQUIRE(shading->children.size() == 1);
    CHECK(shading->children[0].at("d") == "M10,10 L50,10 10,50 Z");
    CHECK(shading->children[0].at("fill") == "#ff8000");
    CHECK(shading->at("opacity") == "0.25");
    const test::XmlElement* strokes = test::svg_layer(svg, "4-strokes");
    REQUIRE(strokes->children.size() == 3);
    CHECK(strokes->children[0].at("d") == "M20,20 L30,25 M40,20 L50,25");  // one path, two runs
    CHECK(strokes->children[1].at("d") == "M60,60 C70,50 80,50 90,60");
    CHECK(strokes->children[2].name == "circle");
    CHECK(strokes->children[2].at("r") == "1.25");
    const test::XmlElement* sil = test::svg_layer(svg, "1-silhouettes");
    CHECK(sil->children.at(0).at("stroke-width") == "1.5");

    struct Recorder : DrawingSink {
        std::vector<std::string> calls;
        void begin_layer(const LayerStyle& s) override { calls.push_back("layer " + s.id); }
        void polyline(std::span<const Vec2> p) override { calls.push_back("polyline " + std::to_string(p.size())); }
        void stroke(const DrawingStroke& s) override {
            calls.push_back("stroke " + std::to_string(s.runs.size()) + "+" + std::to_string(s.curves.size()));
        }
        void dot(const DrawingDot& dot) override { calls.push_back("dot " + std::to_string(dot.radius)); }
        void polygon(const DrawingPolygon& p) override { calls.push_back("polygon " + p.fill); }
    } rec;
    draw(d, rec);
    CHECK(rec.calls == std::vector<std::string>{"layer 6-shading", "polygon #ff8000", "layer 4-strokes", "stroke 2+0",
                                                "stroke 0+1", "dot 1.250000", "layer 1-silhouettes", "polyline 3"});
}

TEST_CASE("public drawing: pages, backgrounds and PNG options") {
    Drawing d = hand_made();
    fit_page(d, "A5landscape", 5.0);
    CHECK(d.page.width_mm == 210.0);
    CHECK(d.page.height_mm == 148.0);
    // 200 mm across for 400 px: 0.5 mm a pixel; the viewBox is the page.
    CHECK(d.page.width == Approx(420.0));
    CHECK(d.page.height == Approx(296.0));
    CHECK(d.page.x == Approx(-10.0));
    CHECK(d.page.y == Approx(-48.0));
    d.background = "#fafafa";
    const test::XmlElement svg = test::parse_xml(to_svg(d));
    CHECK(svg.at("width") == "210mm");
    CHECK(svg.at("height") == "148mm");
    CHECK(svg.at("viewBox") == "-10 -48 420 296");
    REQUIRE(svg.all("rect").size() == 1);
    CHECK(svg.all("rect")[0]->at("fill") == "#fafafa");

    const std::string png = to_png(d, {100, true});
    CHECK(be32(png, 16) == 827);  // 210 mm at 100 dpi
    CHECK(be32(png, 20) == 583);
    CHECK(png.substr(37, 4) == "pHYs");
    CHECK(be32(png, 41) == 3937);

    const auto kind = [](auto f) {
        try {
            f();
        } catch (const Error& e) {
            return std::pair<Error::Kind, std::string>(e.kind(), e.what());
        }
        return std::pair<Error::Kind, std::string>(Error::Kind::io, "no error");
    };
    const auto bad_page = kind([&] { fit_page(d, "B4"); });
    CHECK(bad_page.first == Error::Kind::options);
    CHECK(bad_page.second.find("page \"B4\": expected A4, A3, A5, Letter or WxHmm") == 0);
    const auto bad_margin = kind([&] { fit_page(d, "A4", 200.0); });
    CHECK(bad_margin.first == Error::Kind::options);
    CHECK(bad_margin.second.find("margin 200") == 0);
    const auto bad_dpi = kind([&] { (void)to_png(d, {5, false}); });
    CHECK(bad_dpi.first == Error::Kind::options);
    CHECK(bad_dpi.second.find("from 10 to 2400 dpi") != std::string::npos);
}

TEST_CASE("public drawing: a run's drawing has the eight numbered layers") {
    RunOptions o;
    o.threads = 1;
    const Result r = Model::parse(kTwoSpheres).run(o);
    for (const bool hidden : {false, true}) {
        DrawOptions opt;
        opt.hidden = hidden;
        const Drawing d = make_drawing(r, opt);
        std::vector<std::string> ids;
        for (const DrawingLayer& l : d.layers) ids.push_back(l.style.id);
        CHECK(ids == std::vector<std::string>{"6-shading", "8-rough", "7-hidden", "5-stipples", "4-strokes",
                                              "3-curvature", "2-creases", "1-silhouettes"});
        CHECK(d.layers[2].polylines.empty() == !hidden);
        CHECK_FALSE(d.layers[7].polylines.empty());
        CHECK(d.layers[7].style.stroke_width > d.layers[6].style.stroke_width);
        CHECK(d.layers[2].style.dashed);
    }
}
