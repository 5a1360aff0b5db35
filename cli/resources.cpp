#include "cli/resources.hpp"

#include "blackboard/blackboard.hpp"
#include "blackboard/polygoniser.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include <unistd.h>

namespace smarticles::cli {

namespace {

// Peak resident memory of `smarticles render`, fitted to /usr/bin/time -v
// measurements (docs/cli.md, "Resources"): the process with its libraries
// and thread stacks, then per blackboard voxel (samples, triangles, path
// reports, priorities, the tracing stage's grids) and per BlobTree node
// (tape, bounds, the Embree BVH over primitive supports).
constexpr double kBaseBytes = 24.0 * (1 << 20);
constexpr double kBytesPerVoxel = 7.0 * 1024;
constexpr double kBytesPerNode = 17.0 * 1024;
// The probe's count scaled by (r / probe)² is short where the surface has
// detail finer than the probe's voxels; a margin covers what the
// measurements showed.
constexpr double kVoxelMargin = 1.25;
constexpr int kProbeResolution = 32;

}  // namespace

namespace {

ResourceEstimate with_bytes(double voxels, std::size_t nodes) {
    ResourceEstimate e;
    e.voxels = static_cast<std::uint64_t>(std::ceil(voxels));
    e.bytes = static_cast<std::uint64_t>(kBaseBytes + kBytesPerVoxel * voxels + kBytesPerNode * static_cast<double>(nodes));
    return e;
}

}  // namespace

ResourceEstimate bound_run(const field::Field& field, std::size_t nodes, int resolution) {
    const blackboard::Blackboard board(field.bounds(), {64, resolution});
    const glm::dvec3 extent = field.bounds().hi - field.bounds().lo;
    double cells = 1.0;
    for (int a = 0; a < 3; ++a) cells *= std::ceil(extent[a] / board.voxel_size()) + 1.0;
    ResourceEstimate e = with_bytes(cells * (resolution > kProbeResolution ? kVoxelMargin : 1.0), nodes);
    e.whole_grid = true;
    return e;
}

ResourceEstimate estimate_run(const field::Field& field, std::size_t nodes, int resolution, std::uint64_t limit) {
    if (limit > 0)
        if (ResourceEstimate bound = bound_run(field, nodes, resolution); bound.bytes <= limit) return bound;
    const int probe = std::min(resolution, kProbeResolution);
    blackboard::Blackboard board(field.bounds(), {64, probe});
    blackboard::PolygoniserOptions po;
    po.refine = false;
    po.curvature = false;
    const blackboard::PolygonisationStats st = blackboard::polygonise(field, board, po);
    const double scale = static_cast<double>(resolution) / probe;
    return with_bytes(static_cast<double>(st.voxels) * scale * scale * (resolution > probe ? kVoxelMargin : 1.0), nodes);
}

std::uint64_t default_memory_limit() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGE_SIZE);
    double total = pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 0.0;
    // A container's limit (cgroup v2), when it has one.
    std::ifstream cgroup("/sys/fs/cgroup/memory.max");
    double limit = 0.0;
    if (cgroup >> limit && limit > 0.0 && (total == 0.0 || limit < total)) total = limit;
    return static_cast<std::uint64_t>(0.8 * total) >> 20;
}

std::string format_bytes(std::uint64_t bytes) {
    const double mib = static_cast<double>(bytes) / (1 << 20);
    if (mib >= 1024.0) return fmt::format("{:.1f} GiB", mib / 1024.0);
    return fmt::format("{:.0f} MiB", mib);
}

}  // namespace smarticles::cli
