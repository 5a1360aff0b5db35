#pragma once
// Subcommands of the smarticles CLI: a thin shell over the library.

#include "field/loader.hpp"

#include <CLI/CLI.hpp>

#include <functional>
#include <stdexcept>
#include <string>

namespace smarticles::cli {

/// A subcommand's action; returns the process exit status.
using Action = std::function<int()>;

/// Exit status for bad input (model or request files, arguments).
inline constexpr int kExitInputError = 2;

/// Bad input: main prints "smarticles: error: <what>" and exits with kExitInputError.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// The model file argument and its limits, shared by the subcommands.
struct ModelInput {
    std::string path;
    field::LoadLimits limits;
};

/// Adds the model positional argument and the --max-depth/--max-nodes options.
void add_model_options(CLI::App& cmd, ModelInput& input);

/// Loads the model, printing its warnings on stderr.
/// @throw InputError naming the file and the JSON path
field::LoadResult load_model(const ModelInput& input);

/// Adds --threads N (0: all cores) to a subcommand.
void add_threads_option(CLI::App& cmd, int& threads);

/// Limits TBB to n threads for the lifetime of the returned object (0: all cores).
std::shared_ptr<void> limit_threads(int n);

Action add_info_command(CLI::App& app);
Action add_mesh_command(CLI::App& app);
Action add_render_command(CLI::App& app);

}  // namespace smarticles::cli
