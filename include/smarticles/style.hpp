#pragma once
/// @file
/// @brief Styles: what an illustration holds (strokes, stipples, colour
/// accents) and how its layers look, from a preset or a style file.
///
/// The presets are `outline` (the outlines alone, the default), `hatched`
/// (principal-direction strokes where the surface is in half-tone or
/// shadow), `stippled` (stipples denser where it is darker), `shaded`
/// (colour by `attr` under the lines) and `concept` (all of them). A style
/// file is JSON (docs/styles.md); it may start from a preset
/// (`"extends": "hatched"`) and change what it names.
///
/// @code
/// const smarticles::Style style = smarticles::Style::load("hatched");
/// smarticles::RunOptions o;
/// o.style = &style;                      // what the run lays on the surface
/// const smarticles::Result r = model.run(o);
/// smarticles::DrawOptions d;
/// d.style = &style;                      // how the drawing looks
/// smarticles::write_svg(smarticles::make_drawing(r, d), "out.svg");
/// @endcode

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace smarticles {

/// @brief A style, ready for runs and drawings. Cheap to copy (shared,
/// immutable); safe to use from several threads at once.
class Style {
public:
    /// @brief The `outline` preset.
    Style();
    /// @brief A preset by name.
    /// @throw Error (Kind::options) for an unknown name, listing the presets
    static Style preset(std::string_view name);
    /// @brief A preset by name, else a style file.
    /// @throw Error (Kind::options, with the file, JSON path and expectation)
    static Style load(const std::string& name_or_path);
    /// @brief A style from JSON text.
    /// @throw Error (Kind::options, with the JSON path and expectation)
    static Style parse(std::string_view json);
    /// @brief The presets' names, `outline` first.
    static std::vector<std::string> presets();
    /// @brief A preset's JSON text (what its documented file holds).
    /// @throw Error (Kind::options) for an unknown name
    static std::string preset_text(std::string_view name);

    /// @brief The style's name (its `name`, or the preset's).
    [[nodiscard]] const std::string& name() const;
    /// @brief Whether a run with it lays anything besides the outlines.
    [[nodiscard]] bool illustrates() const;

    struct Impl;
    /// @brief The library's own view (used by the library only).
    [[nodiscard]] const Impl& impl() const { return *impl_; }

private:
    explicit Style(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
    std::shared_ptr<const Impl> impl_;
};

}  // namespace smarticles
