// The writers: PNG with a pHYs chunk of its dpi and a valid CRC, sized by
// the dpi, transparent on request; PDF on the drawing's page in points.

#include "tests/cli/pdf_check.hpp"
#include "tests/render/render_util.hpp"

#include <cairo.h>
#include <catch2/catch.hpp>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>

using namespace smarticles;
using test::at_pixel;
using test::line_of;

namespace {

struct Chunk {
    std::string type, data;
    std::uint32_t crc = 0;
};

std::uint32_t be32(const std::string& s, std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(s[at + i]);
    return v;
}

// The chunks of a PNG, in order.
std::vector<Chunk> chunks(const std::string& png) {
    REQUIRE(png.rfind("\x89PNG\r\n\x1a\n", 0) == 0);
    std::vector<Chunk> out;
    std::size_t at = 8;
    while (at + 12 <= png.size()) {
        const std::uint32_t len = be32(png, at);
        REQUIRE(at + 12 + len <= png.size());
        out.push_back({png.substr(at + 4, 4), png.substr(at + 8, len), be32(png, at + 8 + len)});
        at += 12 + len;
    }
    CHECK(at == png.size());
    return out;
}

std::uint32_t zlib_crc(const Chunk& c) {
    const std::string bytes = c.type + c.data;
    return static_cast<std::uint32_t>(
        crc32(0L, reinterpret_cast<const Bytef*>(bytes.data()), static_cast<uInt>(bytes.size())));
}

struct Reader {
    const std::string* bytes;
    std::size_t at = 0;
};

cairo_status_t read_bytes(void* closure, unsigned char* data, unsigned int length) {
    auto* r = static_cast<Reader*>(closure);
    if (r->at + length > r->bytes->size()) return CAIRO_STATUS_READ_ERROR;
    std::memcpy(data, r->bytes->data() + r->at, length);
    r->at += length;
    return CAIRO_STATUS_SUCCESS;
}

struct Image {
    int width = 0, height = 0;
    std::vector<std::uint32_t> argb;  // premultiplied, as Cairo holds it
    [[nodiscard]] std::uint32_t at(int x, int y) const { return argb[static_cast<std::size_t>(y) * width + x]; }
};

// The PNG decoded by Cairo (which reads what libpng reads).
Image decode(const std::string& png) {
    Reader r{&png};
    cairo_surface_t* s = cairo_image_surface_create_from_png_stream(read_bytes, &r);
    REQUIRE(cairo_surface_status(s) == CAIRO_STATUS_SUCCESS);
    Image img;
    img.width = cairo_image_surface_get_width(s);
    img.height = cairo_image_surface_get_height(s);
    const int stride = cairo_image_surface_get_stride(s);
    const unsigned char* data = cairo_image_surface_get_data(s);
    const cairo_format_t format = cairo_image_surface_get_format(s);
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            std::uint32_t v = 0;
            std::memcpy(&v, data + static_cast<std::ptrdiff_t>(y) * stride + 4 * x, 4);
            if (format == CAIRO_FORMAT_RGB24) v |= 0xff000000u;
            img.argb.push_back(v);
        }
    cairo_surface_destroy(s);
    return img;
}

render::Drawing sample() {
    std::vector<test::OwnedLine> lines;
    lines.push_back(line_of(blackboard::FeatureKind::silhouette, {at_pixel(100, 400), at_pixel(700, 400)}));
    return render::make_drawing(test::ortho_camera(), test::inputs(lines), {});
}

}  // namespace

TEST_CASE("render: PNG with a pHYs chunk of its dpi, sized by the dpi") {
    const render::Drawing d = sample();
    SECTION("96, 240 and 10 dpi") {
        for (const int dpi : {96, 240, 10}) {
            CAPTURE(dpi);
            const std::string png = render::png(d, {dpi, false});
            const std::vector<Chunk> cs = chunks(png);
            REQUIRE(cs.size() >= 4);
            CHECK(cs[0].type == "IHDR");
            CHECK(cs[1].type == "pHYs");
            CHECK(cs.back().type == "IEND");
            std::size_t phys = 0;
            for (const Chunk& c : cs) {
                CHECK(c.crc == zlib_crc(c));  // every chunk's CRC, ours too
                if (c.type != "pHYs") continue;
                ++phys;
                REQUIRE(c.data.size() == 9);
                const auto ppm = static_cast<std::uint32_t>(std::lround(dpi / 0.0254));
                CHECK(be32(c.data, 0) == ppm);
                CHECK(be32(c.data, 4) == ppm);
                CHECK(c.data[8] == '\x01');  // metres
            }
            CHECK(phys == 1);
            // IHDR: the image's pixels at 96 dpi scaled by dpi / 96.
            CHECK(be32(cs[0].data, 0) == static_cast<std::uint32_t>(std::lround(800.0 * dpi / 96.0)));
            CHECK(be32(cs[0].data, 4) == static_cast<std::uint32_t>(std::lround(800.0 * dpi / 96.0)));
        }
    }
    CHECK(render::png_crc(reinterpret_cast<const unsigned char*>("IEND"), 4) == 0xae426082u);
    SECTION("on a page: the page's size in inches × dpi") {
        render::Drawing a4 = d;
        render::fit_page(a4, {210, 297}, 10);
        const std::vector<Chunk> cs = chunks(render::png(a4, {200, false}));
        CHECK(be32(cs[0].data, 0) == static_cast<std::uint32_t>(std::lround(210 / 25.4 * 200)));
        CHECK(be32(cs[0].data, 4) == static_cast<std::uint32_t>(std::lround(297 / 25.4 * 200)));
    }
    SECTION("out of the limits: refused with the reason") {
        CHECK(render::png_limits(d, 9).find("from 10 to 2400 dpi") != std::string::npos);
        render::Drawing big = d;
        render::fit_page(big, {10000, 10000}, 10);
        CHECK(render::png_limits(big, 100).find("more than the limit") != std::string::npos);
        CHECK_THROWS_AS(render::png(big, {100, false}), std::runtime_error);
    }
}

TEST_CASE("render: PNG background: white, the drawing's, or transparent") {
    render::Drawing d = sample();
    const Image white = decode(render::png(d));
    CHECK(white.at(0, 0) == 0xffffffffu);
    CHECK((white.at(400, 400) & 0x00ffffffu) == 0u);  // the silhouette's black ink
    const Image clear = decode(render::png(d, {96, true}));
    CHECK(clear.at(0, 0) >> 24 == 0u);  // alpha 0 at the corner
    CHECK(clear.at(799, 799) >> 24 == 0u);
    CHECK(clear.at(400, 400) >> 24 == 255u);  // the ink is opaque
    d.background = "#102030";
    const Image tinted = decode(render::png(d));
    CHECK(tinted.at(0, 0) == 0xff102030u);
}

TEST_CASE("render: PDF on the drawing's page in points") {
    render::Drawing d = sample();
    SECTION("without a page: the image at 96 dpi, 0.75 point a pixel") {
        const test::PdfSummary pdf = test::read_pdf(render::pdf(d));
        REQUIRE(pdf.media_boxes.size() == 1);
        CHECK(pdf.media_boxes[0] == std::array<double, 4>{0, 0, 600, 600});
    }
    SECTION("A4 and A3 landscape: mm × 72 / 25.4") {
        render::fit_page(d, *render::parse_page("A4"), 10);
        const test::PdfSummary pdf = test::read_pdf(render::pdf(d));
        REQUIRE(pdf.media_boxes.size() == 1);
        CHECK(pdf.media_boxes[0][2] == Approx(210 * 72 / 25.4).margin(0.01));
        CHECK(pdf.media_boxes[0][3] == Approx(297 * 72 / 25.4).margin(0.01));
        render::fit_page(d, *render::parse_page("A3 landscape"), 10);
        const test::PdfSummary wide = test::read_pdf(render::pdf(d));
        CHECK(wide.media_boxes.at(0)[2] == Approx(420 * 72 / 25.4).margin(0.01));
        CHECK(wide.media_boxes.at(0)[3] == Approx(297 * 72 / 25.4).margin(0.01));
        // One stroke for the one polyline, vector.
        test::PathOps ops;
        for (const std::string& c : wide.contents) {
            const auto counted = test::path_ops(c);
            ops.moves += counted.moves, ops.lines += counted.lines, ops.strokes += counted.strokes;
        }
        CHECK(ops.strokes == 1);
        CHECK(ops.moves == 1);
        CHECK(ops.lines == 1);
    }
}
