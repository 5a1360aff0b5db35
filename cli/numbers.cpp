#include "cli/numbers.hpp"

#include "cli/terminal.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>

namespace smarticles::cli {

std::uint64_t parse_whole(std::string_view flag, std::string_view text, std::uint64_t lo, std::uint64_t hi) {
    std::uint64_t v = 0;
    const char* end = text.data() + text.size();
    // from_chars takes no sign, no spaces and no exponent, and reports
    // overflow instead of wrapping or saturating.
    const auto [ptr, ec] = std::from_chars(text.data(), end, v);
    if (text.empty() || ec != std::errc() || ptr != end || v < lo || v > hi)
        throw CLI::ValidationError(fmt::format("{}: expected a whole number from {} to {}, got {}", flag, lo, hi,
                                               Terminal::printable(text)));
    return v;
}

double parse_real(std::string_view flag, std::string_view text, double lo, double hi) {
    double v = 0.0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, v);
    if (text.empty() || ec != std::errc() || ptr != end || !std::isfinite(v) || v < lo || v > hi)
        throw CLI::ValidationError(
            fmt::format("{}: expected a number from {} to {}, got {}", flag, lo, hi, Terminal::printable(text)));
    return v;
}

CLI::Option* add_real_option(CLI::App& cmd, const std::string& names, double& target, double lo, double hi,
                             const std::string& description) {
    const std::string flag = names.substr(names.rfind(',') + 1);
    return cmd
        .add_option_function<std::string>(
            names, [&target, flag, lo, hi](const std::string& text) { target = parse_real(flag, text, lo, hi); },
            description)
        ->type_name("X")
        ->default_str(fmt::format("{}", target));
}

}  // namespace smarticles::cli
