// `smarticles mesh MODEL.json -o mesh.obj|ply`: the manager's rough
// polygonisation (§3.6.4), for a look in any mesh viewer. The output is
// checked before the work and written all or none, as render's.

#include "cli/commands.hpp"

#include "cli/numbers.hpp"
#include "cli/output_files.hpp"

#include "blackboard/mesh.hpp"
#include "blackboard/polygoniser.hpp"
#include "field/field.hpp"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>

namespace smarticles::cli {

namespace {

struct MeshOptions {
    ModelInput input;
    std::string output;
    std::string format;  // "obj" | "ply" | "" (from the extension)
    int resolution = 20;
    int threads = 0;
    bool linear = false;
};

// The bytes write_mesh writes, for stdout and devices: write_mesh takes a
// path with the format's extension, so the mesh goes through a temporary
// file of the system's temporary directory.
std::string mesh_bytes(const blackboard::Mesh& mesh, const std::string& ext) {
    std::string name = (std::filesystem::temp_directory_path() / ("smarticles-mesh-XXXXXX" + ext)).string();
    const int fd = ::mkstemps(name.data(), static_cast<int>(ext.size()));
    if (fd < 0) throw OutputError("mesh: cannot create a temporary file in " + std::filesystem::temp_directory_path().string());
    ::close(fd);
    struct Remove {
        std::string path;
        ~Remove() { ::unlink(path.c_str()); }
    } remove{name};
    blackboard::write_mesh(mesh, name);
    std::ifstream in(name, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in.eof() && in.fail()) throw OutputError("mesh: cannot read back the temporary file " + name);
    return bytes;
}

int run_mesh(const MeshOptions& o) {
    // The format, then the output, before the work.
    OutputFiles outputs;
    std::string ext = o.format.empty() ? "" : "." + o.format;
    const std::size_t out =
        outputs.add("-o", o.output, o.input.path, ext.empty() ? std::vector<std::string>{".obj", ".ply"} : std::vector{ext});
    std::error_code ec;
    const bool is_file = o.output != "-" && (!std::filesystem::exists(o.output, ec) ||
                                             std::filesystem::is_regular_file(o.output, ec));
    if (ext.empty()) {
        if (!is_file) throw InputError("-o " + o.output + ": give --format obj or --format ply for an output that is not a file");
        ext = std::filesystem::path(o.output).extension().string();
    }

    const field::LoadResult loaded = load_model(o.input);
    const auto threads = limit_threads(o.threads);
    const auto t0 = std::chrono::steady_clock::now();
    const field::Field f(loaded.model);
    if (f.bounds().empty())
        throw InputError(o.input.display_name() + ": the model has no surface (its field is never positive)");
    blackboard::Blackboard board(f.bounds(), {64, o.resolution});
    blackboard::PolygoniserOptions po;
    po.refine = !o.linear;
    blackboard::PolygonisationStats st;
    try {
        st = blackboard::polygonise(f, board, po);
    } catch (const std::length_error& e) {
        throw InputError(fmt::format("mesh: {} (lower --res)", e.what()));
    }
    const blackboard::Mesh mesh = blackboard::collect_mesh(board);
    if (mesh.triangles.empty())
        spdlog::warn("mesh: the mesh is empty: no surface at iso {} was found at --res {}", loaded.model.iso, o.resolution);
    if (is_file) outputs.set(out, [&mesh](const std::string& path) { blackboard::write_mesh(mesh, path); });
    else outputs.set(out, mesh_bytes(mesh, ext));
    outputs.commit();
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    spdlog::info("{}: {} vertices, {} triangles from {} voxels, {} field evaluations, {:.3f} s",
                 o.output == "-" ? std::string("stdout") : o.output, mesh.positions.size(), mesh.triangles.size(),
                 st.voxels, st.field_evaluations, secs);
    return 0;
}

}  // namespace

Action add_mesh_command(CLI::App& app) {
    auto o = std::make_shared<MeshOptions>();
    CLI::App* cmd = app.add_subcommand("mesh", "Write the rough polygonisation of a model as .obj or .ply");
    add_model_options(*cmd, o->input);
    cmd->add_option("-o,--output", o->output, "Output mesh (.obj or .ply), - for stdout (with --format)")
        ->type_name("FILE")
        ->required();
    cmd->add_option("--format", o->format, "obj or ply (default: from the file name)")
        ->check(CLI::IsMember({"obj", "ply"}));
    add_whole_option(*cmd, "--res", o->resolution, 1, 1024, "Voxels along the longest axis of the model's bounds");
    add_threads_option(*cmd, o->threads);
    cmd->add_flag("--linear", o->linear, "Linear interpolation of edge crossings instead of refinement on the field");
    return [o] { return run_mesh(*o); };
}

}  // namespace smarticles::cli
