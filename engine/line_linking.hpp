#pragma once
// Line linking (§2.4.1): traced lines cut where they run along lines traced
// before, and open lines of one kind joined where their ends meet.

#include "agents/smarticle.hpp"
#include "agents/tracing.hpp"
#include "blackboard/feature.hpp"

#include <cstdint>
#include <optional>
#include <vector>

namespace smarticles::engine {

/// A piece of a traced line and the surface parts of each of its points.
struct NewPart {
    blackboard::FeatureLine line;
    std::vector<agents::LineParts> surface_parts;
};

/// The parts of a traced line that no line traced before runs along, within
/// `radius` of its segments (two
/// smarticles of one iteration may have traced the same feature); lines that
/// only cross or meet it (junctions, stretches of one line meeting) keep
/// every point: only runs of three or more points along it are cut. With
/// `other_part_radius`, a line of another part than the point's runs along
/// it only within that.
std::vector<NewPart> new_parts(const agents::TraceOutcome& outcome, blackboard::FeatureKind kind,
                               const agents::TracedIndex& traced, double radius,
                               std::optional<double> other_part_radius = std::nullopt);

/// new_parts in two halves, so that the lines traced before can be asked in
/// several indices (each an OR over its lines): marks in `along` (sized to
/// the outcome's points, kept where already set) the points that run along
/// a line of `traced` ...
void mark_running_along(const agents::TraceOutcome& outcome, blackboard::FeatureKind kind,
                        const agents::TracedIndex& traced, double radius, std::optional<double> other_part_radius,
                        std::vector<char>& along);
/// ... and splits the line where the marked points run, as new_parts does.
std::vector<NewPart> new_parts(const agents::TraceOutcome& outcome, blackboard::FeatureKind kind,
                               std::vector<char> along);

/// Joins open lines of one kind whose ends are within `radius`, and within
/// three steps (longest point spacings) of the coarser of the two lines, and
/// head for each other (within 60°, or 25° beyond one and a half steps),
/// nearest pairs first, and closes lines whose own ends meet.
void link_end_points(std::vector<blackboard::FeatureLine>& lines, double radius);

/// Open lines shorter than this many points, once linked, are stubs: a task
/// that started beside a line traced before and hit it after a step, or a
/// sign change of H that faded at once. They are dropped.
inline constexpr std::size_t kMinLinePoints = 3;
void drop_stubs(std::vector<blackboard::FeatureLine>& lines);

/// The key of the grid cell `cell` wide that holds p, offset by (di, dj, dk).
std::uint64_t cell_key(const glm::dvec3& p, double cell, int di = 0, int dj = 0, int dk = 0);

}  // namespace smarticles::engine
