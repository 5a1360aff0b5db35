// `smarticles info MODEL.json`: what a model holds.

#include "cli/commands.hpp"
#include "cli/terminal.hpp"

#include "field/field.hpp"

#include <fmt/format.h>

#include <iostream>
#include <map>
#include <memory>

namespace smarticles::cli {

namespace {

std::string fmt_vec(const glm::dvec3& v) { return fmt::format("[{:.6g}, {:.6g}, {:.6g}]", v.x, v.y, v.z); }

int run_info(const ModelInput& input) {
    const field::LoadResult loaded = load_model(input);
    const field::Model& m = loaded.model;
    const field::Field f(m);

    std::map<std::string, std::size_t> kinds;
    for (const auto& n : m.tree.nodes) ++kinds[field::to_string(n.kind)];
    std::cout << "model: " << Terminal::printable(m.name) << "\n";
    std::cout << "iso: " << m.iso << "\n";
    std::cout << "nodes: " << m.tree.nodes.size() << " (";
    bool first = true;
    for (const auto& [k, n] : kinds) {
        std::cout << (first ? "" : ", ") << k << " " << n;
        first = false;
    }
    std::cout << ")\n";
    std::cout << "primitives: " << m.tree.primitive_count() << "\n";
    std::cout << "depth: " << m.tree.depth() << "\n";
    const field::Box& b = f.bounds();
    if (b.empty()) std::cout << "bounds: empty\n";
    else std::cout << "bounds: " << fmt_vec(b.lo) << " .. " << fmt_vec(b.hi) << "\n";
    std::cout << "support: " << fmt_vec(f.support().lo) << " .. " << fmt_vec(f.support().hi) << "\n";
    std::cout << "labels:";
    const auto labels = m.tree.labels();
    if (labels.empty()) std::cout << " (none)";
    for (const auto& l : labels) std::cout << " " << Terminal::printable(l);
    std::cout << "\n";
    std::cout << "camera: eye " << fmt_vec(m.camera.eye) << " target " << fmt_vec(m.camera.target) << " "
              << m.camera.width << "x" << m.camera.height << (m.camera_given ? "" : " (default)") << "\n";
    std::cout.flush();
    if (!std::cout) throw OutputError("info: write to stdout failed");
    return 0;
}

}  // namespace

Action add_info_command(CLI::App& app) {
    auto o = std::make_shared<ModelInput>();
    CLI::App* cmd = app.add_subcommand("info", "Print node and primitive counts, bounds, iso and labels of a model");
    add_model_options(*cmd, *o);
    return [o] { return run_info(*o); };
}

}  // namespace smarticles::cli
