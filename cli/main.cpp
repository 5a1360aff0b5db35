// smarticles: the command-line tool. Input errors give one line on stderr
// and exit status 2; nothing else escapes as an exception.

#include "cli/commands.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <exception>
#include <iostream>

int main(int argc, char** argv) {
    using namespace smarticles::cli;
    CLI::App app{"smarticles: pen-and-ink illustrations of BlobTree implicit surfaces, drawn by smarticles "
                 "(agents coordinated through a voxel blackboard)."};
    app.set_version_flag("--version", std::string("smarticles ") + SMARTICLES_VERSION);
    app.require_subcommand(1);
    app.fallthrough();
    bool verbose = false;
    app.add_flag("-v,--verbose", verbose, "More log output");
    Action info = add_info_command(app);
    Action mesh = add_mesh_command(app);
    Action render = add_render_command(app);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
        return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
        return app.exit(e);
    } catch (const CLI::ParseError& e) {
        std::cerr << "smarticles: error: " << e.what() << " (see smarticles --help)\n";
        return kExitInputError;
    }
    spdlog::set_default_logger(spdlog::stderr_color_mt("smarticles"));
    spdlog::set_pattern("smarticles: %v");
    spdlog::set_level(verbose ? spdlog::level::debug : spdlog::level::info);
    try {
        if (app.got_subcommand("info")) return info();
        if (app.got_subcommand("mesh")) return mesh();
        if (app.got_subcommand("render")) return render();
    } catch (const InputError& e) {
        std::cerr << "smarticles: error: " << e.what() << "\n";
        return kExitInputError;
    } catch (const std::exception& e) {
        std::cerr << "smarticles: error: " << e.what() << "\n";
        return 1;
    }
    return 0;
}
