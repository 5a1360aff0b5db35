#pragma once
// Subcommands of the smarticles CLI: a thin shell over the library.

#include <CLI/CLI.hpp>

#include <functional>
#include <string>

namespace smarticles::cli {

/// A subcommand's action; returns the process exit status.
using Action = std::function<int()>;

/// Registers `info` on the app and returns its action.
Action add_info_command(CLI::App& app);

/// Exit status for bad input (model or request files, arguments).
inline constexpr int kExitInputError = 2;

}  // namespace smarticles::cli
