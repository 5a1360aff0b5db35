#pragma once
/// @file
/// @brief Plain geometric value types of the public API.

namespace smarticles {

/// @brief A point or vector in object space (model units).
struct Vec3 {
    double x = 0.0;  ///< x coordinate
    double y = 0.0;  ///< y coordinate
    double z = 0.0;  ///< z coordinate

    /// @brief Exact equality of the coordinates.
    friend bool operator==(const Vec3&, const Vec3&) = default;
};

/// @brief A point in image space: pixels of the camera's image, origin at
/// the top left, y pointing down.
struct Vec2 {
    double x = 0.0;  ///< pixels from the left edge
    double y = 0.0;  ///< pixels from the top edge

    /// @brief Exact equality of the coordinates.
    friend bool operator==(const Vec2&, const Vec2&) = default;
};

/// @brief An axis-aligned box; empty when `lo` exceeds `hi` on some axis.
struct Box {
    Vec3 lo{};  ///< lowest corner
    Vec3 hi{};  ///< highest corner

    /// @brief Whether the box holds no point.
    [[nodiscard]] bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
};

}  // namespace smarticles
