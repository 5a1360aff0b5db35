#pragma once
/// @file
/// @brief The view and the lights of a model.

#include <smarticles/vec.hpp>

namespace smarticles {

/// @brief The view used for silhouettes, hidden-line removal and drawings.
///
/// A model without a camera gets one that looks down −z at the centre of
/// its bounds from far enough to frame them (docs/model-format.md).
struct Camera {
    Vec3 eye{0.0, 0.0, 6.0};    ///< the eye point
    Vec3 target{0.0, 0.0, 0.0}; ///< the point looked at (differs from eye)
    Vec3 up{0.0, 1.0, 0.0};     ///< the image's up direction (not parallel to the view)
    double fov_deg = 35.0;      ///< vertical field of view in degrees, in (0, 180)
    int width = 800;            ///< image width in pixels, 1–16384
    int height = 800;           ///< image height in pixels, 1–16384
    bool orthographic = false;  ///< a parallel projection instead of a perspective one
    double ortho_height = 2.0;  ///< orthographic only: the image's height in model units (> 0)
};

/// @brief A point light; reserved for shading (lines do not depend on it).
struct Light {
    Vec3 position{4.0, 6.0, 6.0};  ///< the light's position
};

}  // namespace smarticles
