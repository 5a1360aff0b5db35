#pragma once
// What a run will need, estimated before the work, so that a run that
// would not fit is refused with the numbers and the flag that raises the
// limit, instead of swapping or dying half way (docs/cli.md, "Resources").
//
// The blackboard holds the voxels the surface passes through: about
// resolution² × (surface area over the bounds' largest face), so the
// estimate polygonises the model once at a low resolution (at most 32, a
// few milliseconds) and scales the count by (resolution / probe)², unless
// even every voxel of the grid would fit the limit. Memory is
// a constant, plus a cost per voxel and per BlobTree node, measured as peak
// resident memory of whole runs (numbers in docs/cli.md).

#include "field/field.hpp"

#include <cstdint>
#include <string>

namespace smarticles::cli {

struct ResourceEstimate {
    std::uint64_t voxels = 0;  ///< blackboard voxels at the run's resolution
    std::uint64_t bytes = 0;   ///< peak resident memory of the run
    bool whole_grid = false;   ///< an upper bound: as if the surface passed through every voxel of the grid
};

/// The bound for a run at `resolution` on `field` with every voxel of the
/// blackboard's grid over the bounds (no work: the surface's voxels are
/// fewer), with the probe's margin above its resolution, so that it is
/// never below estimate_run's polygonised count.
ResourceEstimate bound_run(const field::Field& field, std::size_t nodes, int resolution);

/// The estimate for a run at `resolution` on `field`. With a `limit` in
/// bytes that even bound_run's bound fits, that bound, without the probe's
/// polygonisation (at the default --res 20, as much work as the run's own
/// first one); else the probe's count.
ResourceEstimate estimate_run(const field::Field& field, std::size_t nodes, int resolution, std::uint64_t limit = 0);

/// The default of --max-memory, in MiB: 80 % of the physical memory, or of
/// the cgroup's memory.max when that is lower (0 when neither is known).
std::uint64_t default_memory_limit();

/// "1.2 GiB", "340 MiB".
std::string format_bytes(std::uint64_t bytes);

}  // namespace smarticles::cli
