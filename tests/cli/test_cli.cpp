// The smarticles command as a user meets it, run as a subprocess: pipes
// (`-` for stdin and stdout), the global flags, help, strict numbers,
// outputs that are never lost (checked before the work, written all or
// none), write errors, budgets and signals with partial results, colours,
// the progress bar, warnings for empty drawings, resource limits and the
// bash completion.

#include "tests/cli/cli_process.hpp"
#include "tests/cli/pdf_check.hpp"
#include "tests/render/xml_check.hpp"
#include "tests/util/sanitized.hpp"

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <sys/resource.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using smarticles::test::CliResult;
using smarticles::test::CliRun;
using smarticles::test::run_cli;

namespace {

// Sanitizer builds run the CLI several times slower: smaller runs there.
using smarticles::test::kSanitized;

// ThreadSanitizer's runtime defers a signal that arrives while a thread
// blocks in a call it does not treat as blocking (open() of a named pipe
// nobody reads), so a test that signals a CLI held there cannot run in
// that build; it runs in the others.
#if defined(__SANITIZE_THREAD__)
constexpr bool kThreadSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
constexpr bool kThreadSanitizer = true;
#else
constexpr bool kThreadSanitizer = false;
#endif
#else
constexpr bool kThreadSanitizer = false;
#endif

const fs::path kModels = fs::path(SMARTICLES_SOURCE_DIR) / "models";
const std::string kPear = (kModels / "pear.json").string();
const std::string kTwo = (kModels / "two_spheres.json").string();

// A fresh directory per test case.
fs::path scratch(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("smarticles-test-cli-" + std::to_string(::getpid())) / name;
    fs::remove_all(dir);
    fs::create_directories(dir);
    return dir;
}

std::string read_file(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

void write_file(const fs::path& p, const std::string& text) {
    std::ofstream out(p, std::ios::binary);
    out << text;
}

std::set<std::string> listing(const fs::path& dir) {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
    return names;
}

CliResult cli(std::vector<std::string> args) { return run_cli(CliRun{std::move(args)}); }

std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
}

// A random union of `n` point primitives (exact spheres), as JSON.
std::string sphere_union(int n, unsigned seed, double edge, double radius) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-0.5 * edge, 0.5 * edge);
    nlohmann::json kids = nlohmann::json::array();
    for (int i = 0; i < n; ++i)
        kids.push_back({{"prim", "point"}, {"center", {u(rng), u(rng), u(rng)}}, {"radius", radius}});
    return nlohmann::json{{"name", "spheres"}, {"root", {{"op", "union"}, {"children", kids}}}}.dump();
}

bool is_svg(const std::string& s) {
    return s.rfind("<?xml", 0) == 0 && s.find("<svg ") != std::string::npos && s.size() > 7 &&
           s.compare(s.size() - 7, 7, "</svg>\n") == 0;
}

bool is_png(const std::string& s) { return s.rfind("\x89PNG\r\n\x1a\n", 0) == 0; }

}  // namespace

TEST_CASE("render: - is stdin for the model and stdout for an output") {
    SECTION("-o - writes the SVG to stdout, the summary to stderr") {
        const CliResult r = cli({"render", kPear, "-o", "-"});
        CHECK(r.status == 0);
        CHECK(is_svg(r.out));
        CHECK(r.err.find("smarticles: stdout: ") != std::string::npos);
    }
    SECTION("render - -o - reads the model from stdin: the same drawing as from the file") {
        CliRun run{{"render", "-", "-o", "-"}};
        run.stdin_data = read_file(kPear);
        const CliResult piped = run_cli(run);
        const CliResult file = cli({"render", kPear, "-o", "-"});
        CHECK(piped.status == 0);
        CHECK(is_svg(piped.out));
        CHECK(piped.out == file.out);
    }
    SECTION("render models/pear.json -o - | head -c 5 prints the start of the SVG") {
        const std::string cmd = "'" + std::string(SMARTICLES_CLI) + "' render '" + kPear + "' -o - 2>/dev/null | head -c 5";
        FILE* p = ::popen(cmd.c_str(), "r");
        REQUIRE(p != nullptr);
        char buf[16] = {};
        const std::size_t n = std::fread(buf, 1, sizeof buf, p);
        ::pclose(p);
        CHECK(std::string(buf, n) == "<?xml");
    }
    SECTION("--features - and --png - write their bytes to stdout") {
        const CliResult j = cli({"render", kTwo, "--features", "-"});
        CHECK(j.status == 0);
        const auto doc = nlohmann::json::parse(j.out);
        CHECK(doc["format"] == "smarticles-features/1");
        const CliResult p = cli({"render", kTwo, "--png", "-"});
        CHECK(p.status == 0);
        CHECK(is_png(p.out));
    }
    SECTION("two outputs on stdout are refused before the work") {
        const CliResult r = cli({"render", kTwo, "-o", "-", "--features", "-"});
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: --features -: stdout is already taken by -o -; at most one output may be -\n");
        CHECK(r.out.empty());
    }
    SECTION("a bad model on stdin is named stdin") {
        CliRun run{{"render", "-", "-o", "-"}};
        run.stdin_data = R"({"root": {"prim": "point", "center": [0, 0, 0], "radius": -1}})";
        const CliResult r = run_cli(run);
        CHECK(r.status == 2);
        CHECK(r.err.rfind("smarticles: error: stdin: root.radius: ", 0) == 0);
        CHECK(r.out.empty());
    }
    SECTION("info - reads stdin") {
        CliRun run{{"info", "-"}};
        run.stdin_data = read_file(kPear);
        const CliResult r = run_cli(run);
        CHECK(r.status == 0);
        CHECK(r.out.find("primitives: ") != std::string::npos);
    }
}

TEST_CASE("render: -o is optional when --png or --features is given") {
    const fs::path dir = scratch("optional-o");
    SECTION("--features alone writes only features.json") {
        const CliResult r = cli({"render", kTwo, "--features", (dir / "f.json").string()});
        CHECK(r.status == 0);
        CHECK(listing(dir) == std::set<std::string>{"f.json"});
        CHECK(nlohmann::json::parse(read_file(dir / "f.json"))["lines"].size() > 0);
    }
    SECTION("--png alone writes only the PNG") {
        const CliResult r = cli({"render", kTwo, "--png", (dir / "p.png").string()});
        CHECK(r.status == 0);
        CHECK(listing(dir) == std::set<std::string>{"p.png"});
        CHECK(is_png(read_file(dir / "p.png")));
    }
    SECTION("no output at all is an error") {
        const CliResult r = cli({"render", kTwo});
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: render: nothing to write: give -o FILE.svg, --png FILE.png, --pdf FILE.pdf "
                       "or --features FILE.json (- for stdout)\n");
    }
}

TEST_CASE("render: --pdf writes the drawing as a one-page PDF of the SVG's page") {
    const fs::path dir = scratch("pdf");
    // A camera that is not square, so that width and height cannot be swapped.
    auto model = nlohmann::json::parse(read_file(kTwo));
    model["camera"]["width"] = 640;
    model["camera"]["height"] = 360;
    const fs::path wide = dir / "wide.json";
    write_file(wide, model.dump());

    SECTION("the same drawing as the SVG: a page of its size, one stroke per polyline") {
        const CliResult r = cli({"render", wide.string(), "-o", (dir / "a.svg").string(), "--pdf", (dir / "a.pdf").string()});
        REQUIRE(r.status == 0);
        const smarticles::test::XmlElement svg = smarticles::test::parse_xml(read_file(dir / "a.svg"));
        // 640 x 360 pixels at 96 dpi: 169.33 x 95.25 mm, 480 x 270 points.
        CHECK(svg.at("width") == "169.33mm");
        CHECK(svg.at("height") == "95.25mm");
        CHECK(svg.at("viewBox") == "0 0 640 360");
        const std::string bytes = read_file(dir / "a.pdf");
        const smarticles::test::PdfSummary pdf = smarticles::test::read_pdf(bytes);
        CHECK(pdf.header);
        CHECK(pdf.trailer);
        REQUIRE(pdf.media_boxes.size() == 1);
        CHECK(pdf.media_boxes[0][2] == Approx(480).margin(0.01));
        CHECK(pdf.media_boxes[0][3] == Approx(270).margin(0.01));
        // The SVG's paths ("M x,y L x,y x,y ...") and their points, against
        // the PDF's path operators.
        std::size_t polylines = 0, points = 0;
        for (const smarticles::test::XmlElement* path : svg.all("path")) {
            const std::string& d = path->at("d");
            polylines += static_cast<std::size_t>(std::count(d.begin(), d.end(), 'M'));
            points += static_cast<std::size_t>(std::count(d.begin(), d.end(), ','));
        }
        REQUIRE(polylines > 0);
        smarticles::test::PathOps ops;
        for (const std::string& c : pdf.contents) {
            const auto o = smarticles::test::path_ops(c);
            ops.moves += o.moves, ops.lines += o.lines, ops.strokes += o.strokes;
        }
        CAPTURE(polylines, points);
        CHECK(ops.strokes == polylines);
        CHECK(ops.moves == polylines);
        CHECK(ops.lines == points - polylines);
        CHECK(listing(dir) == std::set<std::string>{"a.pdf", "a.svg", "wide.json"});
    }
    SECTION("-o is optional, and - writes the PDF to stdout") {
        const CliResult f = cli({"render", wide.string(), "--pdf", (dir / "only.pdf").string()});
        CHECK(f.status == 0);
        CHECK(listing(dir) == std::set<std::string>{"only.pdf", "wide.json"});
        const CliResult out = cli({"render", wide.string(), "--pdf", "-"});
        CHECK(out.status == 0);
        CHECK(out.out.rfind("%PDF-", 0) == 0);
        CHECK(smarticles::test::read_pdf(out.out).media_boxes.size() == 1);
    }
    SECTION("a directory that takes no files fails before the work, exit 2, nothing written") {
        // /proc takes no new files, whoever runs the test; a directory that
        // does not exist is refused as well.
        for (const std::string& path : {std::string("/proc/smarticles-test.pdf"), (dir / "nodir" / "a.pdf").string()}) {
            CAPTURE(path);
            const CliResult r = cli({"-v", "render", wide.string(), "-o", (dir / "b.svg").string(), "--pdf", path});
            CHECK(r.status == 2);
            CHECK(r.err.rfind("smarticles: error: --pdf " + path + ": ", 0) == 0);
            CHECK(lines_of(r.err).size() == 1);  // nothing logged: no model read, no run
            CHECK(listing(dir) == std::set<std::string>{"wide.json"});
        }
        if (::geteuid() != 0) {
            const fs::path ro = dir / "ro";
            fs::create_directory(ro);
            ::chmod(ro.c_str(), 0500);
            const CliResult r = cli({"render", wide.string(), "--pdf", (ro / "a.pdf").string()});
            ::chmod(ro.c_str(), 0700);
            CHECK(r.status == 2);
            CHECK(r.err.find("cannot create files in the directory") != std::string::npos);
        }
    }
    SECTION("with SOURCE_DATE_EPOCH the same run writes the same bytes, dated then") {
        std::vector<std::string> pdfs;
        for (const char* name : {"r1.pdf", "r2.pdf"}) {
            CliRun run{{"-q", "render", wide.string(), "--pdf", (dir / name).string()}};
            run.env = {{"SOURCE_DATE_EPOCH", "86400"}};
            REQUIRE(run_cli(run).status == 0);
            pdfs.push_back(read_file(dir / name));
        }
        CHECK(pdfs[0] == pdfs[1]);
        // Cairo 1.16 writes the date without its "D:" prefix; later versions with it.
        CHECK(pdfs[0].find("/CreationDate (") != std::string::npos);
        CHECK(pdfs[0].find("19700102000000") != std::string::npos);
    }
    SECTION("a file name that is not .pdf is refused") {
        const CliResult r = cli({"render", wide.string(), "--pdf", (dir / "a.png").string()});
        CHECK(r.status == 2);
        CHECK(r.err.rfind("smarticles: error: --pdf " + (dir / "a.png").string() + ": ", 0) == 0);
        CHECK(listing(dir) == std::set<std::string>{"wide.json"});
    }
}

// The big-endian 32-bit number at a PNG's byte offset.
std::uint32_t png_u32(const std::string& png, std::size_t at) {
    std::uint32_t v = 0;
    for (std::size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(png.at(at + i));
    return v;
}

TEST_CASE("render: --page, --margin, --background, --dpi and --transparent") {
    const fs::path dir = scratch("page");
    const std::vector<std::string> layers = {"6-shading", "8-rough",     "7-hidden",  "5-stipples",
                                             "4-strokes", "3-curvature", "2-creases", "1-silhouettes"};
    SECTION("A4: the SVG and PDF on the page, the PNG at --dpi with its pHYs, the same eight layers") {
        const CliResult r = cli({"render", kTwo, "-o", (dir / "a.svg").string(), "--pdf", (dir / "a.pdf").string(),
                                 "--png", (dir / "a.png").string(), "--page", "A4", "--dpi", "150", "--hidden"});
        REQUIRE(r.status == 0);
        const smarticles::test::XmlElement svg = smarticles::test::parse_xml(read_file(dir / "a.svg"));
        CHECK(svg.at("width") == "210mm");
        CHECK(svg.at("height") == "297mm");
        CHECK(smarticles::test::svg_layers(svg) == layers);
        CHECK(svg.all("rect").empty());
        std::istringstream vb(svg.at("viewBox"));
        double x = 0, y = 0, w = 0, h = 0;
        vb >> x >> y >> w >> h;
        CHECK(w / h == Approx(210.0 / 297.0).epsilon(1e-3));
        CHECK(x < 0.0);
        CHECK(x + w > 800.0);
        const auto pdf = smarticles::test::read_pdf(read_file(dir / "a.pdf"));
        REQUIRE(pdf.media_boxes.size() == 1);
        CHECK(pdf.media_boxes[0][2] == Approx(595.28).margin(0.01));
        CHECK(pdf.media_boxes[0][3] == Approx(841.89).margin(0.01));
        const std::string png = read_file(dir / "a.png");
        REQUIRE(is_png(png));
        CHECK(png_u32(png, 16) == 1240);  // 210 mm at 150 dpi
        CHECK(png_u32(png, 20) == 1754);
        CHECK(png.substr(37, 4) == "pHYs");
        CHECK(png_u32(png, 41) == 5906);  // 150 / 0.0254 pixels per metre
        CHECK(png[25] == '\x02');  // RGB: a filled background
    }
    SECTION("without flags: no background rectangle, the same layers; --background paints one") {
        const CliResult plain = cli({"render", kTwo, "-o", "-"});
        REQUIRE(plain.status == 0);
        const auto svg = smarticles::test::parse_xml(plain.out);
        CHECK(smarticles::test::svg_layers(svg) == layers);
        CHECK(plain.out.find("<rect") == std::string::npos);
        const CliResult white = cli({"render", kTwo, "-o", "-", "--background"});
        REQUIRE(white.status == 0);
        const smarticles::test::XmlElement white_svg = smarticles::test::parse_xml(white.out);
        const auto rects = white_svg.all("rect");
        REQUIRE(rects.size() == 1);
        CHECK(rects[0]->at("fill") == "#ffffff");
        CHECK(rects[0]->at("width") == "800");
        const CliResult tinted = cli({"render", kTwo, "-o", "-", "--background", "#abc", "--rough"});
        REQUIRE(tinted.status == 0);
        CHECK(smarticles::test::parse_xml(tinted.out).all("rect").at(0)->at("fill") == "#aabbcc");
    }
    SECTION("--transparent: a PNG with alpha; the size scales with --dpi") {
        const CliResult r = cli({"render", kTwo, "--png", "-", "--transparent", "--dpi", "48"});
        REQUIRE(r.status == 0);
        REQUIRE(is_png(r.out));
        CHECK(png_u32(r.out, 16) == 400);
        CHECK(png_u32(r.out, 20) == 400);
        CHECK(r.out[25] == '\x06');  // RGBA
    }
    SECTION("bad values: one line naming the flag and what was expected, exit 2, before the work") {
        const std::string svg = (dir / "b.svg").string();
        const std::vector<std::pair<std::vector<std::string>, std::string>> cases = {
            {{"--page", "B5"},
             "--page: expected A4, A3, A5, Letter or WxHmm (e.g. 210x297mm, 1 to 10000 mm), optionally with a "
             "landscape suffix (A4landscape), got B5 (see smarticles --help)"},
            {{"--page", "0x10mm"},
             "--page: expected A4, A3, A5, Letter or WxHmm (e.g. 210x297mm, 1 to 10000 mm), optionally with a "
             "landscape suffix (A4landscape), got 0x10mm (see smarticles --help)"},
            {{"--margin", "-1"}, "--margin: expected a number from 0 to 1000, got -1 (see smarticles --help)"},
            {{"--page", "A4", "--margin", "105"},
             "--margin 105: expected less than half the page's smaller side (105 mm for --page 210x297mm)"},
            {{"--dpi", "0"}, "--dpi: expected a whole number from 10 to 2400, got 0 (see smarticles --help)"},
            {{"--dpi", "2400", "--page", "A3", "--png", (dir / "b.png").string()},
             "--dpi 2400: the PNG would be 28063x39685 pixels, more than the limit of 32767 pixels a side and 256 "
             "Mpx; lower --dpi or use a smaller --page"},
            {{"--background", "#12"},
             "--background: expected a colour #rrggbb, #rgb or a name (white, black, grey, red, green, blue, yellow, "
             "cyan, magenta, orange), got #12 (see smarticles --help)"},
        };
        for (const auto& [extra, message] : cases) {
            CAPTURE(extra);
            std::vector<std::string> args{"-v", "render", kTwo, "-o", svg};
            args.insert(args.end(), extra.begin(), extra.end());
            const CliResult r = cli(args);
            CHECK(r.status == 2);
            // One line, even with -v: nothing was estimated or run.
            CHECK(r.err == "smarticles: error: " + message + "\n");
            CHECK(listing(dir).empty());
        }
    }
}

TEST_CASE("smarticles: -q and -v are global, before or after the command") {
    const fs::path dir = scratch("global-flags");
    const std::string svg = (dir / "a.svg").string();
    const CliResult loud = cli({"render", kTwo, "-o", svg});
    CHECK(loud.status == 0);
    CHECK(loud.err.rfind("smarticles: " + svg + ": ", 0) == 0);  // the summary
    for (const auto& args : std::vector<std::vector<std::string>>{{"--quiet", "render", kTwo, "-o", svg},
                                                                   {"-q", "render", kTwo, "-o", svg},
                                                                   {"render", "--quiet", kTwo, "-o", svg},
                                                                   {"render", kTwo, "-o", svg, "-q"},
                                                                   {"-q", "info", kTwo},
                                                                   {"mesh", "-q", kTwo, "-o", (dir / "m.obj").string()}}) {
        CAPTURE(args);
        const CliResult r = cli(args);
        CHECK(r.status == 0);
        CHECK(r.err.empty());
    }
    for (const auto& args : std::vector<std::vector<std::string>>{{"-v", "render", kTwo, "-o", svg},
                                                                   {"render", kTwo, "-o", svg, "-v"},
                                                                   {"render", "--verbose", kTwo, "-o", svg}}) {
        CAPTURE(args);
        const CliResult r = cli(args);
        CHECK(r.status == 0);
        CHECK(r.err.find("smarticles: manager: polygonised in ") != std::string::npos);
    }
}

TEST_CASE("smarticles help COMMAND is COMMAND --help") {
    for (const std::string command : {"render", "info", "mesh"}) {
        CAPTURE(command);
        const CliResult help = cli({"help", command});
        const CliResult flag = cli({command, "--help"});
        CHECK(help.status == 0);
        CHECK(flag.status == 0);
        CHECK(help.out == flag.out);
        CHECK(help.out.find("Usage: ") != std::string::npos);
    }
    CHECK(cli({"help"}).out == cli({"--help"}).out);
    const CliResult bad = cli({"help", "bogus"});
    CHECK(bad.status == 2);
    CHECK(bad.err == "smarticles: error: help: unknown command 'bogus' (commands: info, mesh, render) (see smarticles "
                     "--help)\n");
}

TEST_CASE("render: numbers that would wrap or saturate are refused") {
    const fs::path dir = scratch("numbers");
    const std::string svg = (dir / "a.svg").string();
    struct Case {
        std::vector<std::string> args;
        std::string message;
    };
    const std::string u64 = "from 0 to 18446744073709551615";
    const std::vector<Case> cases = {
        {{"--seed", "-1"}, "--seed: expected a whole number " + u64 + ", got -1"},
        {{"--seed=-5"}, "--seed: expected a whole number " + u64 + ", got -5"},
        {{"--seed", "1e23"}, "--seed: expected a whole number " + u64 + ", got 1e23"},
        {{"--seed", "18446744073709551616"}, "--seed: expected a whole number " + u64 + ", got 18446744073709551616"},
        {{"--seed", "+3"}, "--seed: expected a whole number " + u64 + ", got +3"},
        {{"--seed", "7x"}, "--seed: expected a whole number " + u64 + ", got 7x"},
        {{"--res", "0"}, "--res: expected a whole number from 1 to 1024, got 0"},
        {{"--res", "2.5"}, "--res: expected a whole number from 1 to 1024, got 2.5"},
        {{"--lod", "11"}, "--lod: expected a whole number from 1 to 10, got 11"},
        {{"--threads=-1"}, "--threads: expected a whole number from 0 to 4096, got -1"},
        {{"--max-evals=-1"}, "--max-evals: expected a whole number " + u64 + ", got -1"},
        {{"--max-depth", "9223372036854775808"}, "--max-depth: expected a whole number from 1 to 1000000, got 9223372036854775808"},
        {{"--time-limit", "nan"}, "--time-limit: expected a number from 0 to 1000000000, got nan"},
        {{"--time-limit", "inf"}, "--time-limit: expected a number from 0 to 1000000000, got inf"},
        {{"--time-limit=-1"}, "--time-limit: expected a number from 0 to 1000000000, got -1"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.args);
        std::vector<std::string> args{"render", kTwo, "-o", svg};
        args.insert(args.end(), c.args.begin(), c.args.end());
        const CliResult r = cli(args);
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: " + c.message + " (see smarticles --help)\n");
        CHECK(!fs::exists(svg));
    }
    SECTION("the largest seed is accepted and recorded") {
        const CliResult r = cli({"render", kTwo, "--features", "-", "--seed", "18446744073709551615"});
        CHECK(r.status == 0);
        CHECK(nlohmann::json::parse(r.out)["stats"]["seed"].get<std::uint64_t>() == 18446744073709551615ull);
    }
}

TEST_CASE("render: outputs are checked before the work and never lost") {
    const fs::path dir = scratch("outputs");
    const fs::path svg = dir / "a.svg", json = dir / "a.json";
    write_file(svg, "OLD SVG");
    write_file(json, "OLD JSON");

    SECTION("a PNG path in a directory that does not exist: nothing written, the old SVG intact, no work done") {
        const CliResult r = cli({"-v", "render", kPear, "-o", svg.string(), "--png", (dir / "nodir" / "a.png").string()});
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: --png " + (dir / "nodir" / "a.png").string() + ": the directory " +
                           (dir / "nodir").string() + " does not exist\n");
        CHECK(read_file(svg) == "OLD SVG");
        CHECK(listing(dir) == std::set<std::string>{"a.json", "a.svg"});
    }
    SECTION("output == input is refused and the input untouched, however the path is spelt") {
        const fs::path model = dir / "m.json";
        fs::copy_file(kPear, model);
        fs::create_symlink(model, dir / "link.json");
        const std::string before = read_file(model);
        for (const std::string& path :
             {model.string(), (dir / "." / "m.json").string(), (dir / ".." / dir.filename() / "m.json").string(),
              (dir / "link.json").string()}) {
            CAPTURE(path);
            const CliResult r = cli({"render", model.string(), "--features", path});
            CHECK(r.status == 2);
            CHECK(r.err == "smarticles: error: --features " + path + ": is the input model; writing it would destroy the model\n");
            CHECK(read_file(model) == before);
        }
        // -o too, with a model whose name ends in .svg.
        const fs::path svg_model = dir / "model.svg";
        fs::copy_file(kPear, svg_model);
        const CliResult r = cli({"render", svg_model.string(), "-o", svg_model.string()});
        CHECK(r.status == 2);
        CHECK(r.err.find(": is the input model;") != std::string::npos);
        CHECK(read_file(svg_model) == before);
    }
    SECTION("a directory as output is refused") {
        const CliResult r = cli({"render", kTwo, "-o", dir.string()});
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: -o " + dir.string() + ": is a directory, expected a file name\n");
    }
    SECTION("two outputs naming the same file are refused") {
        const CliResult r = cli({"render", kTwo, "-o", "/dev/stdout", "--png", "/dev/stdout"});
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: --png /dev/stdout: names the same file as -o /dev/stdout\n");
        CHECK(r.out.empty());
    }
    SECTION("a device is written in place") {
        const CliResult r = cli({"render", kTwo, "-o", "/dev/stdout"});
        CHECK(r.status == 0);
        CHECK(is_svg(r.out));
    }
    SECTION("a wrong extension is refused before the work") {
        const CliResult r = cli({"render", kTwo, "-o", (dir / "a.png").string()});
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: -o " + (dir / "a.png").string() +
                           ": expected a .svg file name (or - for stdout)\n");
    }
    SECTION("-o /dev/full: the write error is an error, exit 2") {
        const CliResult r = cli({"render", kTwo, "-o", "/dev/full"});
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: -o /dev/full: write failed: No space left on device\n");
        const CliResult j = cli({"render", kTwo, "--features", "/dev/full"});
        CHECK(j.status == 2);
        CHECK(j.err == "smarticles: error: --features /dev/full: write failed: No space left on device\n");
    }
    SECTION("stdout on /dev/full: exit 2") {
        CliRun run{{"render", kTwo, "-o", "-"}};
        run.stdout_path = "/dev/full";
        const CliResult r = run_cli(run);
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: -o -: write to stdout failed: No space left on device\n");
    }
    SECTION("a failed write leaves every previous file as it was, and no temporary file") {
        const CliResult r =
            cli({"render", kTwo, "-o", svg.string(), "--features", json.string(), "--png", "/dev/full"});
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: --png /dev/full: write failed: No space left on device; no file was changed\n");
        CHECK(read_file(svg) == "OLD SVG");
        CHECK(read_file(json) == "OLD JSON");
        CHECK(listing(dir) == std::set<std::string>{"a.json", "a.svg"});
    }
    SECTION("a write error on a regular file (EFBIG, as ENOSPC) leaves every previous file as it was") {
        CliRun run{{"render", kPear, "-o", svg.string(), "--features", json.string()}};
        run.file_size_limit = 16384;  // the SVG fits, features.json does not
        const CliResult r = run_cli(run);
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: --features " + json.string() +
                           ": write failed: File too large; no file was changed\n");
        CHECK(read_file(svg) == "OLD SVG");
        CHECK(read_file(json) == "OLD JSON");
        CHECK(listing(dir) == std::set<std::string>{"a.json", "a.svg"});
    }
    SECTION("a successful run replaces the files, keeps their mode and follows symbolic links") {
        ::chmod(svg.c_str(), 0600);
        fs::create_symlink("a.json", dir / "link.json");
        const CliResult r = cli({"render", kTwo, "-o", svg.string(), "--features", (dir / "link.json").string()});
        CHECK(r.status == 0);
        CHECK(is_svg(read_file(svg)));
        CHECK((fs::status(svg).permissions() & fs::perms::all) == (fs::perms::owner_read | fs::perms::owner_write));
        CHECK(fs::is_symlink(dir / "link.json"));
        CHECK(nlohmann::json::parse(read_file(json))["format"] == "smarticles-features/1");
        CHECK(listing(dir) == std::set<std::string>{"a.json", "a.svg", "link.json"});
        // A new file gets 0666 minus the umask.
        const mode_t mask = ::umask(0);
        ::umask(mask);
        const CliResult n = cli({"render", kTwo, "--png", (dir / "new.png").string()});
        CHECK(n.status == 0);
        struct stat st {};
        REQUIRE(::stat((dir / "new.png").c_str(), &st) == 0);
        CHECK((st.st_mode & 0777) == (0666 & ~mask));
    }
    SECTION("an unwritable directory is refused before the work") {
        if (::geteuid() == 0) {
            WARN("running as root: permissions do not apply; the read-only case is not tested");
        } else {
            const fs::path ro = dir / "ro";
            fs::create_directory(ro);
            ::chmod(ro.c_str(), 0500);
            const CliResult r = cli({"render", kTwo, "-o", (ro / "a.svg").string()});
            ::chmod(ro.c_str(), 0700);
            CHECK(r.status == 2);
            CHECK(r.err.find("cannot create files in the directory") != std::string::npos);
        }
    }
    SECTION("mesh: the same checks") {
        const CliResult same = cli({"mesh", kTwo, "-o", kTwo});
        CHECK(same.status == 2);
        const CliResult full = cli({"mesh", kTwo, "-o", "/dev/full", "--format", "obj"});
        CHECK(full.status == 2);
        CHECK(full.err == "smarticles: error: -o /dev/full: write failed: No space left on device\n");
        const CliResult out = cli({"mesh", kTwo, "-o", "-", "--format", "ply"});
        CHECK(out.status == 0);
        CHECK(out.out.rfind("ply\n", 0) == 0);
    }
    SECTION("info: a write error on stdout is an error") {
        CliRun run{{"info", kTwo}};
        run.stdout_path = "/dev/full";
        const CliResult r = run_cli(run);
        CHECK(r.status == 2);
        CHECK(r.err == "smarticles: error: info: write to stdout failed\n");
    }
}

TEST_CASE("render: budgets stop the run and write what was done, marked partial") {
    const fs::path dir = scratch("budgets");
    const fs::path json = dir / "f.json", svg = dir / "f.svg";
    const CliResult full = cli({"render", kPear, "--features", json.string()});
    REQUIRE(full.status == 0);
    const auto whole = nlohmann::json::parse(read_file(json));
    CHECK(whole["partial"] == false);
    // "partial" is the third key, after "format" and "model".
    CHECK(read_file(json).rfind("{\n  \"format\": \"smarticles-features/1\",\n  \"model\": \"pear\",\n  \"partial\": false,\n", 0) == 0);
    const std::uint64_t evals = whole["stats"]["field_evals"];

    SECTION("--max-evals") {
        // A third of the run: reached while tracing, before the last
        // stages (visibility runs on whatever was traced).
        const std::uint64_t budget = evals / 3;
        const CliResult r = cli({"render", kPear, "--features", json.string(), "-o", svg.string(), "--max-evals",
                                 std::to_string(budget)});
        CHECK(r.status == 0);
        const auto doc = nlohmann::json::parse(read_file(json));
        CHECK(doc["partial"] == true);
        CHECK(doc["stats"]["field_evals"].get<std::uint64_t>() >= budget);
        CHECK(doc["stats"]["field_evals"].get<std::uint64_t>() < evals);
        CHECK(is_svg(read_file(svg)));
        const auto err = lines_of(r.err);
        REQUIRE(!err.empty());
        CHECK(err[0].rfind("smarticles: warning: the run stopped early (the budget of --max-evals " + std::to_string(budget) +
                               " field evaluations was reached): the outputs hold the ", 0) == 0);
        CHECK(err[0].find("marked \"partial\": true in features.json") != std::string::npos);
    }
    SECTION("--time-limit") {
        const CliResult r = cli({"render", kPear, "--features", json.string(), "--time-limit", "1e-9"});
        CHECK(r.status == 0);
        CHECK(nlohmann::json::parse(read_file(json))["partial"] == true);
        CHECK(r.err.find("smarticles: warning: the run stopped early (the --time-limit of 1e-09 s was reached)") !=
              std::string::npos);
    }
}

TEST_CASE("render: SIGINT and SIGTERM stop the run, write the partial result and exit 130/143") {
    const fs::path dir = scratch("signals");
    const fs::path model = dir / "spheres.json", json = dir / "f.json", svg = dir / "f.svg";
    // A random union of exact spheres at a resolution whose tracing takes
    // seconds; the signal comes once the tracing stage has begun.
    write_file(model, sphere_union(8, 7, 2.0, 1.0));
    const std::string res = kSanitized ? "80" : "150";
    CliRun run{{"-v", "render", model.string(), "--res", res, "--features", json.string(), "-o", svg.string()}};
    run.signal_when = "rough lines in";
    SECTION("SIGINT: exit 130 with a partial features.json that parses") {
        run.signals = {SIGINT};
        const CliResult r = run_cli(run);
        CHECK(!r.signalled);
        CHECK(r.status == 130);
        INFO("stopped " << r.after_signal_s << " s after the signal");
        CHECK(r.after_signal_s < (kSanitized ? 20.0 : 3.0));
        const auto doc = nlohmann::json::parse(read_file(json));
        CHECK(doc["partial"] == true);
        CHECK(is_svg(read_file(svg)));
        CHECK(r.err.find("smarticles: warning: the run stopped early (interrupted by SIGINT)") != std::string::npos);
        CHECK(listing(dir) == std::set<std::string>{"f.json", "f.svg", "spheres.json"});
    }
    SECTION("SIGTERM: exit 143") {
        run.signals = {SIGTERM};
        const CliResult r = run_cli(run);
        CHECK(r.status == 143);
        CHECK(nlohmann::json::parse(read_file(json))["partial"] == true);
        CHECK(r.err.find("(interrupted by SIGTERM)") != std::string::npos);
    }
    SECTION("a second SIGINT ends the process at once; the previous files stay as they were") {
        write_file(json, "OLD JSON");
        write_file(svg, "OLD SVG");
        run.signals = {SIGINT, SIGINT};
        run.signal_gap_s = 0.01;
        const CliResult r = run_cli(run);
        CHECK(r.signalled);
        CHECK(r.status == 130);
        CHECK(read_file(json) == "OLD JSON");
        CHECK(read_file(svg) == "OLD SVG");
    }
}

TEST_CASE("render: a second signal while the outputs are written removes their temporary files") {
    // The outputs are written in order: the files to temporary files next to
    // them, then devices, then the renames. A named pipe that nobody reads
    // as --features holds the run in the second step, with the temporary
    // files of -o and --png made: the second signal comes then.
    if (kThreadSanitizer) {
        WARN("skipped under ThreadSanitizer: its runtime holds the signals while the CLI blocks opening the pipe");
        return;
    }
    const fs::path dir = scratch("second-signal-writing");
    const fs::path svg = dir / "f.svg", png = dir / "f.png", fifo = dir / "pipe.json";
    write_file(svg, "OLD SVG");
    write_file(png, "OLD PNG");
    REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
    const std::set<std::string> before = listing(dir);
    // The second signal may be of the other kind.
    for (const auto& [first, second] : {std::pair{SIGINT, SIGINT}, std::pair{SIGTERM, SIGTERM}, std::pair{SIGINT, SIGTERM}}) {
        CAPTURE(first, second);
        CliRun run{{"-v", "render", kTwo, "--res", "12", "-o", svg.string(), "--png", png.string(), "--features",
                    fifo.string()}};
        // The engine's last line; the writes begin a few milliseconds later.
        run.signal_when = "manager: visibility of";
        run.signals = {first, second};
        run.signal_gap_s = kSanitized ? 2.0 : 0.5;
        run.timeout_s = 60.0;
        const CliResult r = run_cli(run);
        INFO(r.err);
        CHECK(r.signalled);
        CHECK(r.status == 128 + second);
        CHECK(r.err.find("[test: killed after the timeout]") == std::string::npos);
        CHECK(listing(dir) == before);
        CHECK(read_file(svg) == "OLD SVG");
        CHECK(read_file(png) == "OLD PNG");
    }
}

TEST_CASE("smarticles: warnings and errors are coloured on a terminal only, and never with NO_COLOR") {
    const fs::path dir = scratch("colour");
    const fs::path model = dir / "m.json";
    write_file(model, R"({"root": {"prim": "point", "center": [0, 0, 0], "radius": 1}, "extra": 1})");
    const std::string svg = (dir / "m.svg").string();
    const std::string coloured = "\033[1;35mwarning:\033[0m";
    auto run = [&](bool terminal, std::optional<std::string> no_color) {
        CliRun c{{"render", model.string(), "-o", svg}};
        c.stderr_on_terminal = terminal;
        c.env = {{"NO_COLOR", no_color}};
        return run_cli(c);
    };
    SECTION("terminal") {
        const CliResult r = run(true, std::nullopt);
        CHECK(r.status == 0);
        CHECK(r.err.find("smarticles: " + coloured + " " + model.string() + ": extra: ") != std::string::npos);
    }
    SECTION("terminal, NO_COLOR=1") {
        const CliResult r = run(true, "1");
        CHECK(r.err.find("smarticles: warning: " + model.string() + ": extra: ") != std::string::npos);
        CHECK(r.err.find("\033[1;") == std::string::npos);
    }
    SECTION("terminal, NO_COLOR empty (no-color.org: set and not empty)") {
        CHECK(run(true, "").err.find(coloured) != std::string::npos);
    }
    SECTION("pipe") {
        const CliResult r = run(false, std::nullopt);
        CHECK(r.err.rfind("smarticles: warning: " + model.string() + ": extra: ", 0) == 0);
        CHECK(r.err.find('\033') == std::string::npos);
    }
    SECTION("errors too") {
        const CliResult r = [&] {
            CliRun c{{"render", model.string(), "-o", (dir / "none" / "x.svg").string()}};
            c.stderr_on_terminal = true;
            c.env = {{"NO_COLOR", std::nullopt}};
            return run_cli(c);
        }();
        CHECK(r.status == 2);
        CHECK(r.err.find("smarticles: \033[1;31merror:\033[0m -o ") != std::string::npos);
    }
}

TEST_CASE("render: the progress bar only moves forward and is cleared before the summary") {
    const fs::path dir = scratch("progress");
    CliRun c{{"render", kPear, "--res", "40", "-o", (dir / "p.svg").string()}};
    c.stderr_on_terminal = true;
    const CliResult r = run_cli(c);
    CHECK(r.status == 0);
    // Every "] NN% " the bar drew.
    std::vector<int> shown;
    for (std::size_t at = r.err.find("] "); at != std::string::npos; at = r.err.find("] ", at + 1)) {
        std::size_t i = at + 2;
        while (i < r.err.size() && r.err[i] == ' ') ++i;
        const std::size_t digits = i;
        while (i < r.err.size() && std::isdigit(static_cast<unsigned char>(r.err[i]))) ++i;
        if (i > digits && i < r.err.size() && r.err[i] == '%') shown.push_back(std::stoi(r.err.substr(digits, i - digits)));
    }
    CAPTURE(shown);
    REQUIRE(shown.size() >= 3);
    CHECK(std::is_sorted(shown.begin(), shown.end()));
    CHECK(shown.back() == 100);
    // The summary starts on a cleared line, and nothing of the bar follows it.
    const std::size_t summary = r.err.find("smarticles: " + (dir / "p.svg").string() + ": ");
    REQUIRE(summary != std::string::npos);
    CHECK(r.err.compare(summary - 4, 4, "\r\033[K") == 0);
    CHECK(r.err.find('[', summary) == std::string::npos);
    SECTION("no bar with --quiet, none in a pipe") {
        c.args.push_back("--quiet");
        CHECK(run_cli(c).err.empty());
        CHECK(cli({"render", kPear, "-o", (dir / "p.svg").string()}).err.find('%') == std::string::npos);
    }
}

TEST_CASE("render: an empty drawing is said, with the reason") {
    const fs::path dir = scratch("empty");
    const std::string svg = (dir / "e.svg").string();
    SECTION("the surface is out of the camera's view") {
        const fs::path model = dir / "away.json";
        write_file(model, R"({"root": {"prim": "point", "center": [0, 0, 0], "radius": 1},
                             "camera": {"eye": [0, 0, 6], "target": [0, 0, 12], "up": [0, 1, 0]}})");
        const CliResult r = cli({"render", model.string(), "-o", svg});
        CHECK(r.status == 0);
        CHECK(r.err.find("smarticles: warning: the drawing is empty: the surface is out of the camera's view (none of the ") !=
              std::string::npos);
    }
    SECTION("no surface at this iso") {
        const fs::path model = dir / "iso.json";
        write_file(model, R"({"iso": 0.999, "root": {"prim": "point", "center": [0, 0, 0], "radius": 1}})");
        const CliResult r = cli({"render", model.string(), "-o", svg});
        CHECK(r.status == 0);
        CHECK(r.err.find("smarticles: warning: the drawing is empty: no surface at iso 0.999 was found (the "
                         "polygonisation at --res 20 met no voxel where the field crosses iso; ") != std::string::npos);
    }
    SECTION("the camera inside the surface") {
        const fs::path model = dir / "inside.json";
        write_file(model, R"({"root": {"prim": "point", "center": [0, 0, 0], "radius": 1},
                             "camera": {"eye": [0, 0, 0.1], "target": [0, 0, 0], "up": [0, 1, 0]}})");
        const CliResult r = cli({"render", model.string(), "-o", svg});
        CHECK(r.status == 0);
        CHECK(r.err.find("smarticles: warning: the drawing is empty: the camera is inside the surface (the field at "
                         "camera.eye is 0.970299, above iso 0.5)") != std::string::npos);
    }
    SECTION("a budget that stops the run before any line") {
        const CliResult r = cli({"render", kTwo, "-o", svg, "--max-evals", "1"});
        CHECK(r.status == 0);
        CHECK(r.err.find("smarticles: warning: the drawing is empty: the run stopped (the budget of --max-evals 1 field "
                         "evaluations was reached) before any line was traced") != std::string::npos);
    }
    SECTION("a drawing with lines says nothing") {
        const CliResult r = cli({"render", kTwo, "-o", svg});
        CHECK(r.err.find("warning") == std::string::npos);
    }
}

TEST_CASE("render: a run that would exceed --max-memory is refused before the work") {
    const fs::path dir = scratch("memory");
    const CliResult r = cli({"-v", "render", kPear, "--res", "1024", "--max-memory", "512", "-o", (dir / "a.svg").string()});
    CHECK(r.status == 2);
    const auto err = lines_of(r.err);
    REQUIRE(!err.empty());
    const std::string& line = err.back();
    CAPTURE(line);
    CHECK(line.rfind("smarticles: error: render: --res 1024 needs about ", 0) == 0);
    const std::string tail = " blackboard voxels, 7 BlobTree nodes), more than the limit of 512 MiB: lower --res or raise --max-memory";
    CHECK(line.size() > tail.size());
    CHECK(line.compare(line.size() - tail.size(), tail.size(), tail) == 0);
    CHECK(line.find(" GiB (") != std::string::npos);
    CHECK(r.err.find("manager: polygonised") == std::string::npos);
    CHECK(fs::is_empty(dir));
    SECTION("the probe runs only where the whole grid's bound would not fit") {
        // At --res 20 even every voxel of the grid fits the default limit:
        // no probe (it polygonised as much as the run's first stage).
        const CliResult small = cli({"-v", "render", kPear, "--max-evals", "20000", "-o", (dir / "b.svg").string()});
        CHECK(small.err.find("estimate: at most ") != std::string::npos);
        // At --res 200 the grid's bound (202³ voxels) passes 4 GiB, the
        // surface's voxels do not: the probe's count, and the run goes on.
        const CliResult big = cli({"-v", "render", kPear, "--res", "200", "--max-memory", "4096", "--max-evals",
                                   "20000", "-o", (dir / "c.svg").string()});
        CHECK(big.err.find("estimate: at most ") == std::string::npos);
        CHECK(big.err.find("estimate: ") != std::string::npos);
        CHECK(big.err.find("more than the limit") == std::string::npos);
        CHECK(big.err.find("manager: polygonised") != std::string::npos);
        fs::remove_all(dir);
        fs::create_directories(dir);
    }
    SECTION("running out of memory anyway is one line, exit 2") {
        if (kSanitized) {
            WARN("sanitizer build: address-space limits do not apply");
        } else {
            CliRun run{{"render", kPear, "--res", "200", "--threads", "2", "--max-memory", "0", "-o",
                        (dir / "a.svg").string()}};
            // The child inherits the limit: 256 MiB of address space for a
            // run that needs about 300 MiB of resident memory.
            struct rlimit old {};
            ::getrlimit(RLIMIT_AS, &old);
            struct rlimit lim = old;
            lim.rlim_cur = 256ull << 20;
            ::setrlimit(RLIMIT_AS, &lim);
            const CliResult oom = run_cli(run);
            ::setrlimit(RLIMIT_AS, &old);
            CHECK(oom.status == 2);
            CHECK(oom.err == "smarticles: error: out of memory: the run needs more memory than the system gives it (lower "
                             "--res, or use a smaller model); no output was written\n");
            CHECK(fs::is_empty(dir));
        }
    }
}

TEST_CASE("render: the whole grid's bound is never below the probe's estimate") {
    // The estimate without the probe (every voxel of the grid, `-v` with no
    // limit) against the probe's count (a limit of 1 MiB refuses the run
    // and names it), for the pear, the tooth and the plate at --res 12, 20,
    // 40 and 64 (below the probe's 32 and above): the bound is at least the
    // count, so skipping the probe where the bound fits never lets through a
    // run the probe would have refused.
    auto number_before = [](const std::string& text, const std::string& what) -> std::uint64_t {
        const std::size_t at = text.find(what);
        if (at == std::string::npos) return 0;
        std::size_t start = at;
        while (start > 0 && std::isdigit(static_cast<unsigned char>(text[start - 1]))) --start;
        return std::stoull(text.substr(start, at - start));
    };
    const fs::path dir = scratch("bound");
    for (const std::string model : {kPear, (kModels / "tooth.json").string(), (kModels / "plate.json").string()})
        for (const std::string res : {"12", "20", "40", "64"}) {
            CAPTURE(model, res);
            const CliResult probe = cli({"render", model, "--res", res, "--max-memory", "1", "-o", (dir / "a.svg").string()});
            REQUIRE(probe.status == 2);
            const std::uint64_t counted = number_before(probe.err, " blackboard voxels");
            const CliResult bound = cli({"-v", "render", model, "--res", res, "--max-memory", "0", "--max-evals", "1000",
                                         "-o", (dir / "b.svg").string()});
            const std::string tag = "estimate: at most ";
            const std::size_t at = bound.err.find(tag);
            REQUIRE(at != std::string::npos);
            const std::uint64_t most = std::stoull(bound.err.substr(at + tag.size()));
            CAPTURE(counted, most);
            CHECK(counted > 0);
            CHECK(most >= counted);
        }
}

TEST_CASE("smarticles: bytes from the model file are escaped when printed") {
    const fs::path dir = scratch("escape");
    const fs::path model = dir / "m.json";
    write_file(model, "{\"root\": {\"prim\": \"point\", \"center\": [0, 0, 0], \"radius\": 1}, \"\\u001b[31mred\": 1}");
    const CliResult r = cli({"info", model.string()});
    CHECK(r.status == 0);
    CHECK(r.err.find('\033') == std::string::npos);
    CHECK(r.err.find("\\x1b[31mred") != std::string::npos);
}

TEST_CASE("smarticles: the bash completion knows every command and flag") {
    const std::string script = (fs::path(SMARTICLES_SOURCE_DIR) / "cli" / "smarticles.bash").string();
    // COMPREPLY for a command line whose last word is being completed.
    auto complete = [&](const std::string& line) {
        const std::string cmd = "bash -c 'source \"" + script + "\"; COMP_WORDS=(" + line +
                                "); COMP_CWORD=$((${#COMP_WORDS[@]}-1)); [[ \"" + line +
                                "\" == *\" \" ]] && { COMP_WORDS+=(\"\"); COMP_CWORD=${#COMP_WORDS[@]}-1; }; _smarticles; "
                                "printf \"%s\\n\" \"${COMPREPLY[@]}\"'";
        FILE* p = ::popen(cmd.c_str(), "r");
        std::string out;
        char buf[4096];
        for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) out.append(buf, n);
        ::pclose(p);
        const auto v = lines_of(out);
        return std::set<std::string>(v.begin(), v.end());
    };
    CHECK(complete("smarticles r") == std::set<std::string>{"render"});
    CHECK(complete("smarticles help m") == std::set<std::string>{"mesh"});
    CHECK(complete("smarticles mesh x.json --format ") == std::set<std::string>{"obj", "ply"});
    CHECK(complete("smarticles render x.json --max-") ==
          std::set<std::string>{"--max-depth", "--max-nodes", "--max-evals", "--max-memory"});
    // Every flag of every command's --help is completed.
    for (const std::string command : {"render", "info", "mesh"}) {
        const std::string help = cli({command, "--help"}).out;
        const auto offered = complete("smarticles " + command + " x.json -");
        // The flags of the help text: words that start with - and a letter,
        // split at ',' and '/', up to the first character that is not part
        // of a flag's name.
        std::string word;
        std::istringstream words(help);
        std::size_t flags = 0;
        while (words >> word) {
            std::replace(word.begin(), word.end(), ',', ' ');
            std::replace(word.begin(), word.end(), '/', ' ');
            std::istringstream parts(word);
            for (std::string f; parts >> f;) {
                if (f.size() < 2 || f[0] != '-' || !(std::isalpha(static_cast<unsigned char>(f[1])) || f[1] == '-')) continue;
                f = f.substr(0, f.find_first_not_of("-abcdefghijklmnopqrstuvwxyz"));
                if (f.size() < 2 || f == "--") continue;
                CAPTURE(command, f);
                CHECK(offered.count(f) == 1);
                ++flags;
            }
        }
        CHECK(flags >= 8);
    }
}

TEST_CASE("render: --style lays strokes, stipples and shading; a bad style is refused before the work") {
    const fs::path dir = scratch("style");
    using smarticles::test::parse_xml;
    using smarticles::test::svg_layer;
    auto paths_in = [](const smarticles::test::XmlElement& svg, const std::string& layer, const std::string& tag) {
        const smarticles::test::XmlElement* g = svg_layer(svg, layer);
        return g ? g->all(tag).size() : std::size_t{0};
    };
    SECTION("outline (the default) draws no strokes; hatched, stippled and shaded each fill their layer") {
        const CliResult plain = cli({"render", kPear, "-o", (dir / "outline.svg").string(), "--features",
                                     (dir / "outline.json").string()});
        REQUIRE(plain.status == 0);
        CHECK(nlohmann::json::parse(read_file(dir / "outline.json"))["strokes"].empty());
        const auto svg0 = parse_xml(read_file(dir / "outline.svg"));
        CHECK(paths_in(svg0, "4-strokes", "path") == 0);
        CHECK(paths_in(svg0, "1-silhouettes", "path") > 0);
        for (const std::string style : {"hatched", "stippled", "shaded"}) {
            CAPTURE(style);
            const fs::path svg = dir / (style + ".svg"), json = dir / (style + ".json");
            const CliResult r = cli({"render", kPear, "--style", style, "-o", svg.string(), "--features", json.string()});
            REQUIRE(r.status == 0);
            const auto doc = parse_xml(read_file(svg));
            const nlohmann::json features = nlohmann::json::parse(read_file(json));
            if (style == "hatched") {
                CHECK(paths_in(doc, "4-strokes", "path") > 20);
                CHECK(features["strokes"].size() == paths_in(doc, "4-strokes", "path"));  // one path per stroke, all seen
                for (const auto& s : features["strokes"]) {
                    CHECK((s["direction"] == "principal1" || s["direction"] == "principal2"));
                    CHECK(s["points"].size() == s["visible"].size());
                }
            } else if (style == "stippled") {
                CHECK(paths_in(doc, "5-stipples", "circle") > 100);
                CHECK(features["strokes"][0]["style"] == "stipple");
            } else {
                CHECK(paths_in(doc, "6-shading", "path") > 100);
                CHECK(features["strokes"].empty());
            }
            // The outlines are the same whatever the style.
            CHECK(features["lines"] == nlohmann::json::parse(read_file(dir / "outline.json"))["lines"]);
        }
    }
    SECTION("a style file; its errors name the file, the place and what was expected, exit 2, nothing written") {
        const fs::path mine = dir / "mine.json";
        write_file(mine, R"({"extends": "hatched", "layers": {"strokes": {"colour": "#aa0000", "width": 0.5}}})");
        const CliResult ok = cli({"render", kPear, "--style", mine.string(), "-o", (dir / "mine.svg").string()});
        REQUIRE(ok.status == 0);
        const auto doc = parse_xml(read_file(dir / "mine.svg"));
        const auto* strokes = svg_layer(doc, "4-strokes");
        REQUIRE(strokes != nullptr);
        CHECK(strokes->at("stroke") == "#aa0000");
        const std::vector<std::pair<std::string, std::string>> bad = {
            {R"({"strokes": [{"density": "lots"}]})",
             ": strokes[0].density: expected a number from 0.0 to 100.0, got \"lots\""},
            {R"({"shading": {"primitives": [{"attr": "leaf"}]}})",
             ": shading.primitives[0].attr: no primitive is labelled \"leaf\" (the labels: \"body\", \"top\", \"bite\", "
             "\"stalk\")"},
            {R"({"strokes": [)", ": not valid JSON: parse error"},
        };
        for (const auto& [text, message] : bad) {
            CAPTURE(text);
            write_file(mine, text);
            const fs::path out = dir / "never.svg";
            const CliResult r = cli({"render", kPear, "--style", mine.string(), "-o", out.string()});
            CHECK(r.status == 2);
            const std::vector<std::string> err = lines_of(r.err);
            REQUIRE(err.size() == 1);
            CHECK_THAT(err[0], Catch::Matchers::StartsWith("smarticles: error: --style " + mine.string() + message));
            CHECK_FALSE(fs::exists(out));
        }
        const CliResult unknown = cli({"render", kPear, "--style", "sketchy", "-o", (dir / "never.svg").string()});
        CHECK(unknown.status == 2);
        REQUIRE(lines_of(unknown.err).size() == 1);
        CHECK(lines_of(unknown.err)[0] == "smarticles: error: --style sketchy: neither a preset (outline, hatched, stippled, "
                                      "shaded, concept) nor a readable file");
    }
}
