// smarticles::Style: the style module's Style behind a shared pointer, its
// errors as the API's Error.

#include <smarticles/error.hpp>
#include <smarticles/style.hpp>

#include "api/detail.hpp"

namespace smarticles {

namespace {

template <typename F>
style::Style checked(F&& f) {
    try {
        return f();
    } catch (const style::StyleError& e) {
        throw Error(Error::Kind::options, e.message(), e.json_path(), e.file(), e.expected(), e.got());
    }
}

}  // namespace

Style::Style() : Style(std::make_shared<const Impl>(Impl{style::preset("outline")})) {}

Style Style::preset(std::string_view name) {
    return Style(std::make_shared<const Impl>(Impl{checked([&] { return style::preset(name); })}));
}

Style Style::load(const std::string& name_or_path) {
    return Style(std::make_shared<const Impl>(Impl{checked([&] { return style::load_style(name_or_path); })}));
}

Style Style::parse(std::string_view json) {
    return Style(std::make_shared<const Impl>(Impl{checked([&] { return style::parse_style(json); })}));
}

std::vector<std::string> Style::presets() { return style::preset_names(); }

std::string Style::preset_text(std::string_view name) {
    try {
        return style::preset_text(name);
    } catch (const style::StyleError& e) {
        throw Error(Error::Kind::options, e.message(), e.json_path(), e.file(), e.expected(), e.got());
    }
}

const std::string& Style::name() const { return impl_->style.name; }
bool Style::illustrates() const { return !impl_->style.illustration.empty(); }

}  // namespace smarticles
