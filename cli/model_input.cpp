// What the subcommands share: reading the model and limiting threads.

#include "cli/commands.hpp"

#include <tbb/global_control.h>

#include <iostream>
#include <thread>

namespace smarticles::cli {

void add_model_options(CLI::App& cmd, ModelInput& input) {
    cmd.add_option("model", input.path, "Model file (BlobTree JSON)")->required();
    cmd.add_option("--max-depth", input.limits.max_depth, "Nesting depth limit of the BlobTree")->capture_default_str();
    cmd.add_option("--max-nodes", input.limits.max_nodes, "Node count limit of the BlobTree")->capture_default_str();
}

field::LoadResult load_model(const ModelInput& input) {
    field::LoadResult r;
    try {
        r = field::load_model_file(input.path, input.limits);
    } catch (const field::ModelError& e) {
        throw InputError(input.path + ": " + e.what());
    }
    for (const auto& w : r.warnings) std::cerr << "smarticles: warning: " << input.path << ": " << w << "\n";
    return r;
}

void add_threads_option(CLI::App& cmd, int& threads) {
    cmd.add_option("--threads", threads, "Worker threads (0: all cores)")->capture_default_str()->check(CLI::NonNegativeNumber);
}

std::shared_ptr<void> limit_threads(int n) {
    if (n < 0) throw InputError("--threads: expected a non-negative number, got " + std::to_string(n));
    const int threads = n == 0 ? static_cast<int>(std::max(1u, std::thread::hardware_concurrency())) : n;
    return std::make_shared<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                 static_cast<std::size_t>(threads));
}

}  // namespace smarticles::cli
