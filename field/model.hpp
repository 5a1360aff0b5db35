#pragma once
// A model as read from its JSON file (SPEC §2): the BlobTree, the iso value,
// the camera and the lights.

#include "field/blob_tree.hpp"

#include <optional>
#include <string>
#include <vector>

namespace smarticles::field {

/// @brief The view used for silhouettes and drawings (SPEC §2).
struct Camera {
    glm::dvec3 eye{0.0, 0.0, 6.0};
    glm::dvec3 target{0.0};
    glm::dvec3 up{0.0, 1.0, 0.0};
    double fov_deg = 35.0;
    int width = 800;
    int height = 800;
    bool orthographic = false;
    double ortho_height = 2.0;

    /// Unit view vector from the eye to x (seed eq 2.17); for an orthographic
    /// camera the constant viewing direction.
    [[nodiscard]] glm::dvec3 view_vector(const glm::dvec3& x) const;
};

struct Light {
    glm::dvec3 position{4.0, 6.0, 6.0};
};

/// @brief A loaded model. `camera` and `lights` always hold the values in
/// use: the file's, or defaults framing the model's bounds (SPEC §2).
struct Model {
    std::string name;
    double iso = 0.5;
    BlobTree tree;
    Camera camera;
    bool camera_given = false;
    std::vector<Light> lights;
};

/// The default camera for a model with the given bounds: looks down -z at the
/// centre of the bounds from +z, far enough to frame them with a margin.
Camera default_camera(const Box& bounds);

/// The default light: above and to the right of the eye.
Light default_light(const Camera& camera);

}  // namespace smarticles::field
