#include "field/model.hpp"

#include <glm/gtc/constants.hpp>

#include <algorithm>
#include <cmath>

namespace smarticles::field {

glm::dvec3 Camera::view_vector(const glm::dvec3& x) const {
    if (orthographic) return glm::normalize(target - eye);
    return glm::normalize(x - eye);
}

Camera default_camera(const Box& bounds) {
    Camera cam;
    const glm::dvec3 c = bounds.empty() ? glm::dvec3(0.0) : bounds.center();
    const glm::dvec3 e = bounds.empty() ? glm::dvec3(2.0) : bounds.extent();
    const double half = 0.5 * std::max(e.x, e.y);
    // Distance at which the larger of the x/y half-extents fills 80 % of the
    // half field of view, measured from the front face of the bounds.
    const double fov = glm::radians(cam.fov_deg);
    const double dist = 0.5 * e.z + half / (0.8 * std::tan(0.5 * fov));
    cam.target = c;
    cam.eye = c + glm::dvec3(0.0, 0.0, dist);
    cam.up = {0.0, 1.0, 0.0};
    cam.ortho_height = 2.5 * half;
    return cam;
}

Light default_light(const Camera& camera) {
    const glm::dvec3 fwd = glm::normalize(camera.target - camera.eye);
    const glm::dvec3 right = glm::normalize(glm::cross(fwd, camera.up));
    const glm::dvec3 up = glm::cross(right, fwd);
    const double dist = glm::length(camera.target - camera.eye);
    return Light{camera.eye + 0.6 * dist * right + 0.9 * dist * up};
}

}  // namespace smarticles::field
