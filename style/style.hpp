#pragma once
// Styles: what an illustration holds (strokes, stipples, colour accents:
// engine::IllustrationOptions) and how its layers look (width, colour,
// opacity, caps and joins), from a preset name or a JSON file
// (docs/styles.md). A file may start from a preset ("extends") and change
// what it names; everything it does not name keeps the preset's value.

#include "engine/illustration.hpp"
#include "render/drawing.hpp"

#include <map>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles::style {

/// How one layer of the drawing looks; unset fields keep the drawing's defaults.
struct LayerLook {
    std::optional<double> width;    ///< stroke width in pixels of an 800-pixel image
    std::optional<std::string> colour;  ///< "#rrggbb"
    std::optional<double> opacity;  ///< 0–1
    std::optional<std::string> cap;   ///< butt, round, square
    std::optional<std::string> join;  ///< miter, round, bevel
    std::optional<bool> dashed;
    std::optional<double> radius;   ///< dots and stipples: radius in pixels of an 800-pixel image
};

/// The layer names a style may set, as in the SVG's numbered layers.
inline constexpr std::string_view kLayerNames[] = {"silhouettes", "creases", "curvature", "strokes",
                                                   "stipples",    "shading", "hidden",    "rough"};

struct Style {
    std::string name = "outline";
    engine::IllustrationOptions illustration;
    std::map<std::string, LayerLook, std::less<>> layers;  ///< by layer name (kLayerNames)
    std::optional<std::string> background;  ///< the colour shading blends into (and --background's default)
    std::optional<double> curve_scale;      ///< curved strokes' scalar (eqs 2.8–2.11): how far they bend
    std::optional<bool> width_by_depth;     ///< outlines thinner with distance
};

/// "#rrggbb" as RGB components 0–1 (the text must be such a colour).
glm::dvec3 rgb(const std::string& hex);

/// The drawing's look under a style: render's defaults with what the style
/// sets (layers by name, background, curve scale, width by depth).
render::DrawingStyle drawing_style(const Style& style);

/// A style file that cannot be used: where (a JSON path such as
/// "strokes[0].density") and what was expected.
class StyleError : public std::runtime_error {
public:
    /// what() is "json_path: message" ("message" without a path).
    StyleError(std::string json_path, const std::string& message, std::string expected = {}, std::string got = {});
    /// The same error, what() prefixed with the file it came from.
    [[nodiscard]] StyleError in_file(const std::string& file) const;
    [[nodiscard]] const std::string& json_path() const noexcept { return path_; }
    [[nodiscard]] const std::string& message() const noexcept { return message_; }  ///< without path and file
    [[nodiscard]] const std::string& file() const noexcept { return file_; }        ///< empty: from text
    [[nodiscard]] const std::string& expected() const noexcept { return expected_; }
    [[nodiscard]] const std::string& got() const noexcept { return got_; }

private:
    std::string path_, message_, file_, expected_, got_;
};

/// The presets, in the order `--help` lists them: outline (default, the
/// outlines alone), hatched, stippled, shaded, concept.
std::vector<std::string> preset_names();
/// A preset's JSON text (what docs/styles/NAME.json holds).
/// @throw StyleError for an unknown name
std::string preset_text(std::string_view name);
/// A preset as a Style. @throw StyleError for an unknown name
Style preset(std::string_view name);

/// Limits of a style file.
inline constexpr std::size_t kMaxStyleBytes = 1 << 20;
inline constexpr std::size_t kMaxFamilies = 64;
inline constexpr std::size_t kMaxShades = 4096;

/// A style from JSON text. @throw StyleError naming the place
Style parse_style(std::string_view text);
/// `--style NAME|FILE.json`: a preset by name, else a file.
/// @throw StyleError naming the file and the place
Style load_style(const std::string& name_or_path);

}  // namespace smarticles::style
