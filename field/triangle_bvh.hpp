#pragma once
// Triangles in an Embree BVH, for ray casts: where a ray meets them, in
// order along it. The visibility test casts rays against the blackboard's
// rough mesh to learn where an occluder probably is; the field decides.
//
// Threading: as PrimitiveBvh's (field/detail/primitive_bvh.hpp): the
// process's Embree device is shared, building and releasing happen under
// one process-wide mutex, the build runs on the calling thread alone; casts
// are const, take no lock and may run on many threads at once.

#include <glm/glm.hpp>

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

typedef struct RTCDeviceTy* RTCDevice;
typedef struct RTCSceneTy* RTCScene;

namespace smarticles::field {

class TriangleBvh {
public:
    /// @param triangles indices into `vertices`; the side that
    ///        (v1 − v0) × (v2 − v0) points to is a triangle's front
    /// @param device_config string for rtcNewDevice (empty: the build's default)
    /// @throw std::invalid_argument for an index out of range
    /// @throw std::runtime_error when Embree reports an error at set-up
    TriangleBvh(std::span<const glm::dvec3> vertices, std::span<const std::array<std::uint32_t, 3>> triangles,
                const std::string& device_config = {});
    ~TriangleBvh();
    TriangleBvh(const TriangleBvh&) = delete;
    TriangleBvh& operator=(const TriangleBvh&) = delete;

    /// A hit: the ray parameter, and whether the ray goes from a
    /// triangle's front to its back there.
    struct Hit {
        double t = 0.0;
        bool entering = false;
    };
    /// The first hits of the ray o + t·d with t in (t_min, t_max), in
    /// order, at most out.size() of them; returns how many. In float, as
    /// Embree casts: each t is good to about 1e-6 of the scene's size.
    std::size_t hits(const glm::dvec3& o, const glm::dvec3& d, double t_min, double t_max, std::span<Hit> out) const;

    [[nodiscard]] std::size_t size() const { return triangles_; }

private:
    RTCDevice device_ = nullptr;
    RTCScene scene_ = nullptr;
    std::size_t triangles_ = 0;
};

}  // namespace smarticles::field
