#pragma once
// Numeric options parsed strictly: a whole number is digits only, in the
// option's range, so that "--seed -1" (which strtoull would wrap to 2^64 - 1),
// "-5" or "1e23" (which a conversion to an integer would saturate) are
// refused with one line naming the flag, the range and what was given.

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <string_view>

namespace smarticles::cli {

/// @brief The whole number `text` (decimal digits only) in [lo, hi].
/// @throw CLI::ValidationError "FLAG: expected a whole number from LO to HI, got TEXT"
std::uint64_t parse_whole(std::string_view flag, std::string_view text, std::uint64_t lo, std::uint64_t hi);

/// @brief The finite real number `text` in [lo, hi].
/// @throw CLI::ValidationError "FLAG: expected a number from LO to HI, got TEXT"
double parse_real(std::string_view flag, std::string_view text, double lo, double hi);

/// Adds `--name N` that stores a whole number in [lo, hi] into `target`
/// (any unsigned or signed integer type that holds the range).
template <class T>
CLI::Option* add_whole_option(CLI::App& cmd, const std::string& names, T& target, std::uint64_t lo, std::uint64_t hi,
                              const std::string& description) {
    const std::string flag = names.substr(names.rfind(',') + 1);
    return cmd
        .add_option_function<std::string>(
            names,
            [&target, flag, lo, hi](const std::string& text) {
                target = static_cast<T>(parse_whole(flag, text, lo, hi));
            },
            description)
        ->type_name("N")
        ->default_str(std::to_string(target));
}

/// Adds `--name X` that stores a finite real number in [lo, hi] into `target`.
CLI::Option* add_real_option(CLI::App& cmd, const std::string& names, double& target, double lo, double hi,
                             const std::string& description);

}  // namespace smarticles::cli
