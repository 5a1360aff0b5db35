#pragma once
// Integer voxel identifiers (i, j, k) (§3.6.1) and the keys of grid points
// and grid edges that the polygoniser shares between neighbouring voxels.

#include <cstddef>
#include <cstdint>
#include <functional>

namespace smarticles::blackboard {

struct VoxelKey {
    std::int32_t i = 0, j = 0, k = 0;

    friend bool operator==(const VoxelKey&, const VoxelKey&) = default;
    friend auto operator<=>(const VoxelKey&, const VoxelKey&) = default;
    VoxelKey operator+(const VoxelKey& o) const { return {i + o.i, j + o.j, k + o.k}; }
};

/// Hash of a voxel key: the [GWW86]-style prime products, finished with a
/// 64-bit mixer so that the low bits (which pick a shard) are well spread.
inline std::uint64_t hash_key(const VoxelKey& v) {
    std::uint64_t h = static_cast<std::uint64_t>(static_cast<std::uint32_t>(v.i)) * 73856093ull ^
                      static_cast<std::uint64_t>(static_cast<std::uint32_t>(v.j)) * 19349663ull ^
                      static_cast<std::uint64_t>(static_cast<std::uint32_t>(v.k)) * 83492791ull;
    h ^= h >> 33;
    h *= 0xff51afd7ed558ccdull;
    h ^= h >> 33;
    h *= 0xc4ceb9fe1a85ec53ull;
    h ^= h >> 33;
    return h;
}

struct VoxelKeyHash {
    std::size_t operator()(const VoxelKey& v) const { return static_cast<std::size_t>(hash_key(v)); }
};

/// A grid point (a voxel corner) packed into 64 bits, 21 bits per axis.
using GridPoint = std::uint64_t;

inline constexpr std::int32_t kGridOffset = 1 << 20;

inline GridPoint grid_point(std::int32_t i, std::int32_t j, std::int32_t k) {
    return (static_cast<std::uint64_t>(i + kGridOffset) << 42) | (static_cast<std::uint64_t>(j + kGridOffset) << 21) |
           static_cast<std::uint64_t>(k + kGridOffset);
}

/// An edge between two grid points, lower point first.
struct GridEdge {
    GridPoint a = 0, b = 0;
    friend bool operator==(const GridEdge&, const GridEdge&) = default;
    friend auto operator<=>(const GridEdge&, const GridEdge&) = default;
};

inline GridEdge grid_edge(GridPoint p, GridPoint q) { return p < q ? GridEdge{p, q} : GridEdge{q, p}; }

struct GridEdgeHash {
    std::size_t operator()(const GridEdge& e) const {
        std::uint64_t h = e.a * 0x9e3779b97f4a7c15ull ^ (e.b + 0x632be59bd9b4e019ull + (e.a << 6) + (e.a >> 2));
        h ^= h >> 31;
        return static_cast<std::size_t>(h * 0xbf58476d1ce4e5b9ull);
    }
};

}  // namespace smarticles::blackboard
