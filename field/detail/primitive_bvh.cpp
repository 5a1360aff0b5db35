#include "field/detail/primitive_bvh.hpp"

#include <embree3/rtcore.h>
#include <spdlog/spdlog.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

namespace smarticles::field::detail {

namespace {

void on_device_error(void*, RTCError code, const char* message) {
    spdlog::error("embree: error {}: {}", static_cast<int>(code), message ? message : "");
}

void check(RTCDevice device, const char* what) {
    const RTCError e = rtcGetDeviceError(device);
    if (e != RTC_ERROR_NONE)
        throw std::runtime_error(std::string("embree: ") + what + " failed with error " + std::to_string(e));
}

// Embree stores float bounds: round outward so they stay conservative.
float down(double v) {
    const float f = static_cast<float>(v);
    return static_cast<double>(f) <= v ? f : std::nextafter(f, -std::numeric_limits<float>::infinity());
}
float up(double v) {
    const float f = static_cast<float>(v);
    return static_cast<double>(f) >= v ? f : std::nextafter(f, std::numeric_limits<float>::infinity());
}

void bounds_callback(const RTCBoundsFunctionArguments* args) {
    const auto& boxes = *static_cast<const std::vector<Box>*>(args->geometryUserPtr);
    const Box& b = boxes[args->primID];
    RTCBounds* o = args->bounds_o;
    o->lower_x = down(b.lo.x);
    o->lower_y = down(b.lo.y);
    o->lower_z = down(b.lo.z);
    o->upper_x = up(b.hi.x);
    o->upper_y = up(b.hi.y);
    o->upper_z = up(b.hi.z);
}

struct Query {
    const std::vector<Box>* bounds;
    Box box;  // for point queries lo == hi == the point
    std::vector<std::uint32_t>* out;
};

bool query_callback(RTCPointQueryFunctionArguments* args) {
    auto* q = static_cast<Query*>(args->userPtr);
    if ((*q->bounds)[args->primID].overlaps(q->box)) q->out->push_back(args->primID);
    return false;  // the query domain is unchanged
}

// Every call that creates, commits or releases an Embree object holds this
// (the header says why).
std::mutex& embree_mutex() {
    static std::mutex m;
    return m;
}

// The devices in use, one per configuration string, with their users; only
// touched under embree_mutex().
struct SharedDevice {
    std::string config;
    RTCDevice device = nullptr;
    std::size_t users = 0;
};
std::vector<SharedDevice>& shared_devices() {
    static std::vector<SharedDevice> devices;
    return devices;
}

RTCDevice acquire_device(const std::string& config) {
    std::vector<SharedDevice>& devices = shared_devices();
    for (SharedDevice& d : devices)
        if (d.config == config) {
            ++d.users;
            return d.device;
        }
    RTCDevice device = rtcNewDevice(config.empty() ? nullptr : config.c_str());
    if (!device) throw std::runtime_error("embree: cannot create a device (rtcNewDevice)");
    rtcSetDeviceErrorFunction(device, on_device_error, nullptr);
    devices.push_back({config, device, 1});
    return device;
}

void release_device(RTCDevice device) {
    std::vector<SharedDevice>& devices = shared_devices();
    for (auto it = devices.begin(); it != devices.end(); ++it)
        if (it->device == device) {
            if (--it->users == 0) {
                rtcReleaseDevice(device);
                devices.erase(it);
            }
            return;
        }
}

}  // namespace

PrimitiveBvh::PrimitiveBvh(std::vector<Box> bounds, const std::string& device_config)
    : bounds_(std::move(bounds)) {
#ifdef SMARTICLES_EMBREE_DEVICE_CONFIG
    const std::string config = device_config.empty() ? SMARTICLES_EMBREE_DEVICE_CONFIG : device_config;
#else
    const std::string& config = device_config;
#endif
    const std::lock_guard lock(embree_mutex());
    device_ = acquire_device(config);
    try {
        scene_ = rtcNewScene(device_);
        check(device_, "rtcNewScene");
        RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
        rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(bounds_.size()));
        rtcSetGeometryUserData(geom, &bounds_);
        rtcSetGeometryBoundsFunction(geom, bounds_callback, &bounds_);
        rtcCommitGeometry(geom);
        rtcAttachGeometry(scene_, geom);
        rtcReleaseGeometry(geom);
        // On the calling thread alone: no worker of the caller's arenas runs
        // a piece of the build. Embree is not instrumented, so the parts of
        // oneTBB inlined into it (the build's wait) would hide from
        // ThreadSanitizer how the caller waits for those workers; and the
        // build of a few thousand boxes takes a millisecond anyway.
        tbb::task_arena alone(1, 1);
        alone.execute([&] { rtcCommitScene(scene_); });
        check(device_, "building the primitive BVH");
    } catch (...) {
        if (scene_) rtcReleaseScene(scene_);
        release_device(device_);
        throw;
    }
}

PrimitiveBvh::~PrimitiveBvh() {
    const std::lock_guard lock(embree_mutex());
    if (scene_) rtcReleaseScene(scene_);
    if (device_) release_device(device_);
}

void PrimitiveBvh::overlapping(const Box& box, std::vector<std::uint32_t>& out) const {
    if (bounds_.empty() || box.empty()) return;
    Query q{&bounds_, box, &out};
    const glm::dvec3 c = box.center();
    RTCPointQuery pq;
    pq.x = static_cast<float>(c.x);
    pq.y = static_cast<float>(c.y);
    pq.z = static_cast<float>(c.z);
    pq.time = 0.0f;
    // A sphere around the box (rounded up): every overlapping support is reached.
    pq.radius = up(0.5 * box.diagonal() * (1.0 + 1e-6) + 1e-6 * glm::length(c));
    RTCPointQueryContext ctx;
    rtcInitPointQueryContext(&ctx);
    rtcPointQuery(scene_, &pq, &ctx, query_callback, &q);
}

void PrimitiveBvh::containing(const glm::dvec3& p, std::vector<std::uint32_t>& out) const {
    if (bounds_.empty()) return;
    Query q{&bounds_, Box{p, p}, &out};
    RTCPointQuery pq;
    pq.x = static_cast<float>(p.x);
    pq.y = static_cast<float>(p.y);
    pq.z = static_cast<float>(p.z);
    pq.time = 0.0f;
    pq.radius = up(1e-6 * (1.0 + glm::length(p)));  // covers rounding p to float
    RTCPointQueryContext ctx;
    rtcInitPointQueryContext(&ctx);
    rtcPointQuery(scene_, &pq, &ctx, query_callback, &q);
}

}  // namespace smarticles::field::detail
