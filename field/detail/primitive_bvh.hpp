#pragma once
// An Embree BVH over the support bounds of the primitives (user geometry,
// one primitive per BlobTree leaf), queried with rtcPointQuery. Built once at
// set-up; queries are const and may run on many threads at once.
//
// Threading: BVHs may be built and destroyed from any threads at once. The
// Embree device is shared by every BVH of the process with the same device
// configuration (Embree's advice: one device per application; creating a
// device reconfigures Embree's process-wide tasking state), reference
// counted; creating and releasing devices and scenes and committing scenes
// (the BVH build) happen under one process-wide mutex. The build runs on the
// calling thread alone, in an arena of its own. Embree's own locks are
// invisible to ThreadSanitizer, and its device set-up touches global state;
// the mutex orders all of it. Queries take no lock.

#include "field/box.hpp"
#include "field/ray_span.hpp"

#include <cstdint>
#include <span>
#include <string>
#include <vector>

typedef struct RTCDeviceTy* RTCDevice;
typedef struct RTCSceneTy* RTCScene;

namespace smarticles::field::detail {

class PrimitiveBvh {
public:
    /// @param bounds world-space support of each primitive
    /// @param device_config string for rtcNewDevice (e.g. "verbose=1"; empty: Embree's defaults)
    /// @throw std::runtime_error when Embree reports an error at set-up
    PrimitiveBvh(std::vector<Box> bounds, const std::string& device_config);
    ~PrimitiveBvh();
    PrimitiveBvh(const PrimitiveBvh&) = delete;
    PrimitiveBvh& operator=(const PrimitiveBvh&) = delete;

    /// Appends to `out` the primitives whose support overlaps `box` (unsorted).
    void overlapping(const Box& box, std::vector<std::uint32_t>& out) const;
    /// Appends to `out` the primitives whose support contains `p` (unsorted).
    void containing(const glm::dvec3& p, std::vector<std::uint32_t>& out) const;

    /// Appends to `out` the parameter interval [t0, t1] ⊆ [0, t_max] of the
    /// ray o + t·d inside each primitive's support that the ray meets
    /// (unsorted, one per support; computed in double against the double
    /// boxes; the BVH's float boxes are padded so that
    /// grazing rays still reach them).
    void ray_intervals(const glm::dvec3& o, const glm::dvec3& d, double t_max, std::vector<RaySpan>& out) const;

    [[nodiscard]] const std::vector<Box>& bounds() const { return bounds_; }

private:
    std::vector<Box> bounds_;
    RTCDevice device_ = nullptr;  // shared, see above
    RTCScene scene_ = nullptr;
};

}  // namespace smarticles::field::detail
