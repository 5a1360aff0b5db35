#pragma once
// Subcommands of the smarticles CLI: a thin shell over the library.
//
// Exit statuses (docs/cli.md): 0 done (also a run stopped by --max-evals or
// --time-limit, which says so); 1 an internal error; 2 bad input, bad
// arguments, an output that cannot be written, a run refused for its
// resources or out of memory; 128 + N a run stopped by signal N (130 for
// SIGINT, 143 for SIGTERM) after writing what it had.

#include "field/loader.hpp"

#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>

namespace smarticles::cli {

/// A subcommand's action; returns the process exit status.
using Action = std::function<int()>;

/// Exit status for bad input (model files, arguments, outputs, resources).
inline constexpr int kExitInputError = 2;
/// Exit status for an internal error (a bug).
inline constexpr int kExitInternalError = 1;

/// Bad input: main prints "smarticles: error: <what>" and exits with kExitInputError.
class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// An output that could not be written (disk full, I/O error); exit status
/// kExitInputError, as bad input: the run's result is not where it was asked.
class OutputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

/// The model file argument ("-": stdin) and its limits, shared by the subcommands.
struct ModelInput {
    std::string path;
    field::LoadLimits limits;
    /// The name in messages: the path, or "stdin".
    [[nodiscard]] std::string display_name() const { return path == "-" ? "stdin" : path; }
};

/// Adds the model positional argument and the --max-depth/--max-nodes options.
void add_model_options(CLI::App& cmd, ModelInput& input);

/// Loads the model (from stdin for "-"), printing its warnings on stderr.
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
