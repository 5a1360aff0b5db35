// smarticles: the command-line tool. Errors give one line on stderr and the
// exit statuses of commands.hpp; nothing escapes as an exception.

#include "cli/commands.hpp"
#include "cli/terminal.hpp"

#include <spdlog/spdlog.h>

#include <exception>
#include <new>
#include <string>
#include <string_view>
#include <vector>

namespace {

using namespace smarticles::cli;

// `smarticles [global options] help [COMMAND]` is `smarticles COMMAND
// --help` (or `smarticles --help`): the same text, from the same place.
std::vector<std::string> rewrite_help(int argc, char** argv, const CLI::App& app) {
    std::vector<std::string> args(argv, argv + argc);
    for (std::size_t i = 1; i < args.size(); ++i) {
        if (!args[i].empty() && args[i][0] == '-') continue;  // a global flag before the command
        if (args[i] != "help") break;
        std::vector<std::string> out(args.begin(), args.begin() + static_cast<std::ptrdiff_t>(i));
        if (i + 1 < args.size()) {
            const std::string& command = args[i + 1];
            bool known = false;
            for (const CLI::App* sub : app.get_subcommands({}))
                known = known || (sub->get_name() == command && command != "help");
            if (!known)
                throw CLI::ValidationError("help: unknown command '" + Terminal::printable(command) +
                                           "' (commands: info, mesh, render)");
            out.push_back(command);
        }
        out.push_back("--help");
        return out;
    }
    return args;
}

}  // namespace

int main(int argc, char** argv) {
    Terminal& term = Terminal::instance();
    term.set_up_logging();

    CLI::App app{"smarticles: pen-and-ink illustrations of BlobTree implicit surfaces, drawn by smarticles "
                 "(agents coordinated through a voxel blackboard)."};
    app.set_version_flag("--version", std::string("smarticles ") + SMARTICLES_VERSION);
    app.require_subcommand(1);
    app.fallthrough();  // the global flags after the command too: `smarticles render --quiet ...`
    bool quiet = false;
    bool verbose = false;
    app.add_flag("-q,--quiet", quiet, "No progress bar and no summary: only warnings and errors");
    app.add_flag("-v,--verbose", verbose, "Debug log: every task and why its smarticle stopped");
    Action info = add_info_command(app);
    Action mesh = add_mesh_command(app);
    Action render = add_render_command(app);
    CLI::App* help = app.add_subcommand("help", "Show a command's help, as COMMAND --help does");
    std::string help_topic;
    help->add_option("command", help_topic, "info, mesh or render");
    app.footer("Exit status: 0 done, 2 bad input or output, 130/143 interrupted (docs/cli.md).");
    for (CLI::App* sub : {app.get_subcommand("info"), app.get_subcommand("mesh"), app.get_subcommand("render")})
        sub->footer("Global flags, before or after the command: -q/--quiet, -v/--verbose.");

    try {
        std::vector<std::string> args = rewrite_help(argc, argv, app);
        std::vector<const char*> cargs;
        for (const std::string& a : args) cargs.push_back(a.c_str());
        app.parse(static_cast<int>(cargs.size()), const_cast<char**>(cargs.data()));
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        spdlog::error("{} (see smarticles --help)", e.what());
        return kExitInputError;
    }
    term.set_verbosity(quiet, verbose);
    try {
        if (app.got_subcommand("info")) return info();
        if (app.got_subcommand("mesh")) return mesh();
        if (app.got_subcommand("render")) return render();
    } catch (const InputError& e) {
        term.end_progress();
        spdlog::error("{}", e.what());
        return kExitInputError;
    } catch (const OutputError& e) {
        term.end_progress();
        spdlog::error("{}", e.what());
        return kExitInputError;
    } catch (const std::bad_alloc&) {
        term.end_progress();
        spdlog::error("out of memory: the run needs more memory than the system gives it (lower --res, or use a "
                      "smaller model); no output was written");
        return kExitInputError;
    } catch (const std::exception& e) {
        term.end_progress();
        spdlog::error("{}", e.what());
        return kExitInternalError;
    }
    return 0;
}
