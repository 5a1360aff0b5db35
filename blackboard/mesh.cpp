#include "blackboard/mesh.hpp"

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <unordered_map>

namespace smarticles::blackboard {

double Mesh::area() const {
    double a = 0.0;
    for (const auto& t : triangles)
        a += 0.5 * glm::length(glm::cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]));
    return a;
}

Mesh collect_mesh(const Blackboard& board) {
    Mesh m;
    std::unordered_map<GridEdge, std::uint32_t, GridEdgeHash> index;
    for (const VoxelKey& k : board.keys()) {
        board.read(k, [&](const Voxel& v) {
            std::vector<std::uint32_t> local(v.vertices.size());
            for (std::size_t i = 0; i < v.vertices.size(); ++i) {
                auto [it, added] = index.try_emplace(v.vertex_edges[i], static_cast<std::uint32_t>(m.positions.size()));
                if (added) {
                    m.positions.push_back(v.vertices[i].position);
                    const double l = glm::length(v.vertices[i].gradient);
                    m.normals.push_back(l > 0.0 ? -v.vertices[i].gradient / l : glm::dvec3(0.0));
                }
                local[i] = it->second;
            }
            for (const Triangle& t : v.triangles) m.triangles.push_back({local[t.v[0]], local[t.v[1]], local[t.v[2]]});
        });
    }
    return m;
}

MeshFormat mesh_format(const std::string& path) {
    const std::string ext = std::filesystem::path(path).extension().string();
    if (ext == ".obj") return MeshFormat::obj;
    if (ext == ".ply") return MeshFormat::ply;
    throw std::runtime_error(path + ": expected a .obj or .ply file name");
}

void write_mesh(const Mesh& mesh, const std::string& path) {
    const MeshFormat format = mesh_format(path);
    std::ofstream out(path);
    if (!out) throw std::runtime_error(path + ": cannot open for writing");
    out.precision(9);
    if (format == MeshFormat::obj) {
        out << "# smarticles rough polygonisation\n";
        for (const auto& p : mesh.positions) out << "v " << p.x << ' ' << p.y << ' ' << p.z << '\n';
        for (const auto& n : mesh.normals) out << "vn " << n.x << ' ' << n.y << ' ' << n.z << '\n';
        for (const auto& t : mesh.triangles)
            out << "f " << t[0] + 1 << "//" << t[0] + 1 << ' ' << t[1] + 1 << "//" << t[1] + 1 << ' ' << t[2] + 1
                << "//" << t[2] + 1 << '\n';
    } else {
        out << "ply\nformat ascii 1.0\ncomment smarticles rough polygonisation\n"
            << "element vertex " << mesh.positions.size() << "\n"
            << "property float x\nproperty float y\nproperty float z\n"
            << "property float nx\nproperty float ny\nproperty float nz\n"
            << "element face " << mesh.triangles.size() << "\nproperty list uchar int vertex_indices\nend_header\n";
        for (std::size_t i = 0; i < mesh.positions.size(); ++i) {
            const auto& p = mesh.positions[i];
            const auto& n = mesh.normals[i];
            out << p.x << ' ' << p.y << ' ' << p.z << ' ' << n.x << ' ' << n.y << ' ' << n.z << '\n';
        }
        for (const auto& t : mesh.triangles) out << "3 " << t[0] << ' ' << t[1] << ' ' << t[2] << '\n';
    }
    if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace smarticles::blackboard
