#pragma once
// What a run will need, estimated before the work, so that a run that
// would not fit is refused with the numbers and the flag that raises the
// limit, instead of swapping or dying half way (docs/cli.md, "Resources").
//
// The blackboard holds the voxels the surface passes through: about
// resolution² × (surface area over the bounds' largest face), so the
// estimate polygonises the model once at a low resolution (at most 32, a
// few milliseconds) and scales the count by (resolution / probe)². Memory is
// a constant, plus a cost per voxel and per BlobTree node, measured as peak
// resident memory of whole runs (numbers in docs/cli.md).

#include "field/field.hpp"

#include <cstdint>
#include <string>

namespace smarticles::cli {

struct ResourceEstimate {
    std::uint64_t voxels = 0;  ///< blackboard voxels at the run's resolution
    std::uint64_t bytes = 0;   ///< peak resident memory of the run
};

/// The estimate for a run at `resolution` on `field`.
ResourceEstimate estimate_run(const field::Field& field, std::size_t nodes, int resolution);

/// The default of --max-memory, in MiB: 80 % of the physical memory, or of
/// the cgroup's memory.max when that is lower (0 when neither is known).
std::uint64_t default_memory_limit();

/// "1.2 GiB", "340 MiB".
std::string format_bytes(std::uint64_t bytes);

}  // namespace smarticles::cli
