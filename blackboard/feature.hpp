#pragma once
// Feature outlines (SPEC §5.1): the kinds, the stages, points found on them
// and the polylines they form.

#include <glm/glm.hpp>

#include <cstdint>
#include <optional>
#include <string_view>
#include <vector>

namespace smarticles::blackboard {

enum class FeatureKind : std::uint8_t { silhouette, crease, curvature, user };
inline constexpr std::size_t kFeatureKinds = 4;
enum class Stage : std::uint8_t { rough, traced };

inline std::string_view to_string(FeatureKind k) {
    switch (k) {
    case FeatureKind::silhouette: return "silhouette";
    case FeatureKind::crease: return "crease";
    case FeatureKind::curvature: return "curvature";
    case FeatureKind::user: return "user";
    }
    return "?";
}
inline std::string_view to_string(Stage s) { return s == Stage::rough ? "rough" : "traced"; }

/// A point identified on a feature (§5.3, §5.6).
/// The parts of the surface a point of a feature lies on (field::Sample::part):
/// one for a silhouette or a curvature line (other == part), the two that
/// meet there for a crease.
struct LineParts {
    std::uint64_t part = 0, other = 0;
    [[nodiscard]] bool has(std::uint64_t p) const { return p == part || p == other; }
    friend bool operator==(const LineParts&, const LineParts&) = default;
};

struct FeaturePoint {
    glm::dvec3 position{0.0};
    FeatureKind kind = FeatureKind::silhouette;
    /// The parts of the surface it lies on, when the samples it was found
    /// between tell them.
    std::optional<LineParts> parts = std::nullopt;
};

/// A polyline along a feature.
struct FeatureLine {
    FeatureKind kind = FeatureKind::silhouette;
    Stage stage = Stage::rough;
    bool closed = false;
    std::vector<glm::dvec3> points;
};

}  // namespace smarticles::blackboard
