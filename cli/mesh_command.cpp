// `smarticles mesh MODEL.json -o mesh.obj|ply`: the manager's rough
// polygonisation (§3.6.4), for a look in any mesh viewer.

#include "cli/commands.hpp"

#include "blackboard/mesh.hpp"
#include "blackboard/polygoniser.hpp"
#include "field/field.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <iostream>
#include <memory>

namespace smarticles::cli {

namespace {

struct MeshOptions {
    ModelInput input;
    std::string output;
    int resolution = 20;
    int threads = 0;
    bool linear = false;
};

int run_mesh(const MeshOptions& o) {
    try {
        blackboard::mesh_format(o.output);  // before the work, not after it
    } catch (const std::runtime_error& e) {
        throw InputError(e.what());
    }
    const field::LoadResult loaded = load_model(o.input);
    const auto threads = limit_threads(o.threads);
    const auto t0 = std::chrono::steady_clock::now();
    const field::Field f(loaded.model);
    if (f.bounds().empty()) throw InputError(o.input.path + ": the model has no positive field (empty bounds)");
    blackboard::Blackboard board(f.bounds(), {64, o.resolution});
    blackboard::PolygoniserOptions po;
    po.refine = !o.linear;
    const auto st = blackboard::polygonise(f, board, po);
    const blackboard::Mesh mesh = blackboard::collect_mesh(board);
    try {
        blackboard::write_mesh(mesh, o.output);
    } catch (const std::runtime_error& e) {
        throw InputError(e.what());
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "smarticles: " << o.output << ": " << mesh.positions.size() << " vertices, " << mesh.triangles.size()
              << " triangles from " << st.voxels << " voxels, " << st.field_evaluations << " field evaluations, "
              << secs << " s\n";
    return 0;
}

}  // namespace

Action add_mesh_command(CLI::App& app) {
    auto o = std::make_shared<MeshOptions>();
    CLI::App* cmd = app.add_subcommand("mesh", "Write the rough polygonisation of a model as .obj or .ply");
    add_model_options(*cmd, o->input);
    cmd->add_option("-o,--output", o->output, "Output mesh (.obj or .ply)")->required();
    cmd->add_option("--res", o->resolution, "Voxels along the longest axis of the model's bounds")
        ->capture_default_str()
        ->check(CLI::Range(1, 1024));
    add_threads_option(*cmd, o->threads);
    cmd->add_flag("--linear", o->linear, "Linear interpolation of edge crossings instead of refinement on the field");
    return [o] { return run_mesh(*o); };
}

}  // namespace smarticles::cli
