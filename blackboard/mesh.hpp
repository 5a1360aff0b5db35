#pragma once
// The blackboard's triangles as one welded mesh (vertices shared through
// their grid edges), and its export to OBJ and PLY with vertex normals.

#include "blackboard/blackboard.hpp"

#include <array>
#include <string>
#include <vector>

namespace smarticles::blackboard {

struct Mesh {
    std::vector<glm::dvec3> positions;
    std::vector<glm::dvec3> normals;  ///< unit outward normals (−∇f/|∇f|)
    std::vector<std::array<std::uint32_t, 3>> triangles;

    [[nodiscard]] double area() const;
};

/// Collects every voxel's triangles in key order.
Mesh collect_mesh(const Blackboard& board);

enum class MeshFormat { obj, ply };

/// The format a path's extension names.
/// @throw std::runtime_error naming the path when it is neither .obj nor .ply
MeshFormat mesh_format(const std::string& path);

/// Writes the mesh as .obj or .ply, chosen by the path's extension.
/// @throw std::runtime_error naming the path when it cannot be written or
/// the extension is neither .obj nor .ply
void write_mesh(const Mesh& mesh, const std::string& path);

}  // namespace smarticles::blackboard
