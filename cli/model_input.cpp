// What the subcommands share: reading the model and limiting threads.

#include "cli/commands.hpp"

#include "cli/numbers.hpp"

#include <spdlog/spdlog.h>
#include <tbb/global_control.h>

#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <thread>

namespace smarticles::cli {

namespace {

// The model from stdin, read up to one byte past the size limit so that
// parse_model refuses an oversized input as it refuses an oversized file.
std::string read_stdin(std::size_t limit) {
    std::string text;
    char buf[1 << 16];
    while (text.size() <= limit) {
        const ssize_t n = ::read(STDIN_FILENO, buf, sizeof buf);
        if (n == 0) break;
        if (n < 0) {
            if (errno == EINTR) continue;
            throw InputError(std::string("stdin: cannot read the model: ") + std::strerror(errno));
        }
        text.append(buf, static_cast<std::size_t>(n));
    }
    return text;
}

}  // namespace

void add_model_options(CLI::App& cmd, ModelInput& input) {
    cmd.add_option("model", input.path, "Model file (BlobTree JSON), - for stdin")->required();
    add_whole_option(cmd, "--max-depth", input.limits.max_depth, 1, 1'000'000, "Nesting depth limit of the BlobTree");
    add_whole_option(cmd, "--max-nodes", input.limits.max_nodes, 1, 100'000'000, "Node count limit of the BlobTree");
}

field::LoadResult load_model(const ModelInput& input) {
    field::LoadResult r;
    try {
        if (input.path == "-") r = field::parse_model(read_stdin(input.limits.max_file_bytes), input.limits, "model");
        else r = field::load_model_file(input.path, input.limits);
    } catch (const field::ModelError& e) {
        throw InputError(input.display_name() + ": " + e.what());
    }
    for (const auto& w : r.warnings) spdlog::warn("{}: {}", input.display_name(), w);
    return r;
}

void add_threads_option(CLI::App& cmd, int& threads) {
    add_whole_option(cmd, "--threads", threads, 0, 4096, "Worker threads (0: all cores)");
}

std::shared_ptr<void> limit_threads(int n) {
    const int threads = n == 0 ? static_cast<int>(std::max(1u, std::thread::hardware_concurrency())) : n;
    return std::make_shared<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                 static_cast<std::size_t>(threads));
}

}  // namespace smarticles::cli
