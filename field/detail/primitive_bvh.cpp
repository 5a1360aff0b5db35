#include "field/detail/primitive_bvh.hpp"
#include "field/triangle_bvh.hpp"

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
    // A little wider still (the queries test the double boxes again), so
    // that a ray rounded to float meets every box the double ray touches.
    const Box& b = boxes[args->primID];
    auto pad = [](double v) { return 1e-6 * (1.0 + std::abs(v)); };
    RTCBounds* o = args->bounds_o;
    o->lower_x = down(b.lo.x - pad(b.lo.x));
    o->lower_y = down(b.lo.y - pad(b.lo.y));
    o->lower_z = down(b.lo.z - pad(b.lo.z));
    o->upper_x = up(b.hi.x + pad(b.hi.x));
    o->upper_y = up(b.hi.y + pad(b.hi.y));
    o->upper_z = up(b.hi.z + pad(b.hi.z));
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

// The slab test of a ray against one double box, clipped to [0, t_max].
bool ray_box(const Box& b, const glm::dvec3& o, const glm::dvec3& d, double t_max, double& t0, double& t1) {
    t0 = 0.0;
    t1 = t_max;
    for (int a = 0; a < 3; ++a) {
        if (d[a] == 0.0) {
            if (o[a] < b.lo[a] || o[a] > b.hi[a]) return false;
            continue;
        }
        double u = (b.lo[a] - o[a]) / d[a], v = (b.hi[a] - o[a]) / d[a];
        if (u > v) std::swap(u, v);
        t0 = std::max(t0, u);
        t1 = std::min(t1, v);
    }
    return t0 <= t1;
}

// rtcOccluded1's context: the ray in double and where its stretches go.
struct RayContext {
    RTCIntersectContext base;  // first: Embree hands back a pointer to it
    const std::vector<Box>* bounds;
    glm::dvec3 o, d;
    double t_max;
    std::vector<RaySpan>* out;
};

// Records the ray's stretch inside one support and reports no hit, so that
// traversal goes on to every support the ray meets.
void occluded_callback(const RTCOccludedFunctionNArguments* args) {
    if (args->N != 1 || !args->valid[0]) return;
    const auto* c = reinterpret_cast<const RayContext*>(args->context);
    double t0, t1;
    if (ray_box((*c->bounds)[args->primID], c->o, c->d, c->t_max, t0, t1)) c->out->push_back({t0, t1, args->primID});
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

// The configuration asked for, or the build's default.
std::string configuration(const std::string& device_config) {
#ifdef SMARTICLES_EMBREE_DEVICE_CONFIG
    return device_config.empty() ? SMARTICLES_EMBREE_DEVICE_CONFIG : device_config;
#else
    return device_config;
#endif
}

// Commits a scene on the calling thread alone: no worker of the caller's
// arenas runs a piece of the build. Embree is not instrumented, so the
// parts of oneTBB inlined into it (the build's wait) would hide from
// ThreadSanitizer how the caller waits for those workers; and the builds
// here (a few thousand boxes or triangles) take a millisecond or so anyway.
void commit_alone(RTCScene scene) {
    tbb::task_arena alone(1, 1);
    alone.execute([&] { rtcCommitScene(scene); });
}

}  // namespace

PrimitiveBvh::PrimitiveBvh(std::vector<Box> bounds, const std::string& device_config)
    : bounds_(std::move(bounds)) {
    const std::lock_guard lock(embree_mutex());
    device_ = acquire_device(configuration(device_config));
    try {
        scene_ = rtcNewScene(device_);
        check(device_, "rtcNewScene");
        RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_USER);
        rtcSetGeometryUserPrimitiveCount(geom, static_cast<unsigned>(bounds_.size()));
        rtcSetGeometryUserData(geom, &bounds_);
        rtcSetGeometryBoundsFunction(geom, bounds_callback, &bounds_);
        rtcSetGeometryOccludedFunction(geom, occluded_callback);
        rtcCommitGeometry(geom);
        rtcAttachGeometry(scene_, geom);
        rtcReleaseGeometry(geom);
        commit_alone(scene_);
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


void PrimitiveBvh::ray_intervals(const glm::dvec3& o, const glm::dvec3& d, double t_max,
                                 std::vector<RaySpan>& out) const {
    if (bounds_.empty() || !(t_max >= 0.0)) return;
    RayContext c{{}, &bounds_, o, d, t_max, &out};
    rtcInitIntersectContext(&c.base);
    RTCRay ray{};
    ray.org_x = static_cast<float>(o.x);
    ray.org_y = static_cast<float>(o.y);
    ray.org_z = static_cast<float>(o.z);
    ray.dir_x = static_cast<float>(d.x);
    ray.dir_y = static_cast<float>(d.y);
    ray.dir_z = static_cast<float>(d.z);
    ray.tnear = 0.0f;
    // Rounded up, and a little more for the float origin and direction:
    // the double test above clips to t_max exactly.
    ray.tfar = t_max > 1e30 ? std::numeric_limits<float>::infinity() : up(t_max * (1.0 + 1e-5) + 1e-5);
    ray.mask = 0xffffffffu;
    ray.flags = 0;
    rtcOccluded1(scene_, &c.base, &ray);
}

}  // namespace smarticles::field::detail

namespace smarticles::field {

using detail::acquire_device;
using detail::check;
using detail::commit_alone;
using detail::configuration;
using detail::embree_mutex;
using detail::release_device;

TriangleBvh::TriangleBvh(std::span<const glm::dvec3> vertices, std::span<const std::array<std::uint32_t, 3>> triangles,
                         const std::string& device_config)
    : triangles_(triangles.size()) {
    for (const auto& t : triangles)
        for (const std::uint32_t i : t)
            if (i >= vertices.size())
                throw std::invalid_argument("triangle BVH: vertex index " + std::to_string(i) + " out of range (" +
                                            std::to_string(vertices.size()) + " vertices)");
    const std::lock_guard lock(embree_mutex());
    device_ = acquire_device(configuration(device_config));
    try {
        scene_ = rtcNewScene(device_);
        check(device_, "rtcNewScene");
        if (!triangles.empty()) {
            RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
            auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                  3 * sizeof(float), vertices.size()));
            auto* ix = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                      3 * sizeof(unsigned), triangles.size()));
            check(device_, "rtcSetNewGeometryBuffer");
            for (std::size_t i = 0; i < vertices.size(); ++i)
                for (int a = 0; a < 3; ++a) v[3 * i + a] = static_cast<float>(vertices[i][a]);
            for (std::size_t i = 0; i < triangles.size(); ++i)
                for (int a = 0; a < 3; ++a) ix[3 * i + a] = triangles[i][a];
            rtcCommitGeometry(geom);
            rtcAttachGeometry(scene_, geom);
            rtcReleaseGeometry(geom);
        }
        commit_alone(scene_);
        check(device_, "building the triangle BVH");
    } catch (...) {
        if (scene_) rtcReleaseScene(scene_);
        release_device(device_);
        throw;
    }
}

TriangleBvh::~TriangleBvh() {
    const std::lock_guard lock(embree_mutex());
    if (scene_) rtcReleaseScene(scene_);
    if (device_) release_device(device_);
}

std::size_t TriangleBvh::hits(const glm::dvec3& o, const glm::dvec3& d, double t_min, double t_max,
                              std::span<Hit> out) const {
    if (triangles_ == 0) return 0;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    std::size_t n = 0;
    double from = t_min;
    while (n < out.size() && from < t_max) {
        RTCRayHit rh;
        rh.ray.org_x = static_cast<float>(o.x);
        rh.ray.org_y = static_cast<float>(o.y);
        rh.ray.org_z = static_cast<float>(o.z);
        rh.ray.dir_x = static_cast<float>(d.x);
        rh.ray.dir_y = static_cast<float>(d.y);
        rh.ray.dir_z = static_cast<float>(d.z);
        rh.ray.tnear = static_cast<float>(from);
        rh.ray.tfar = static_cast<float>(std::min(t_max, 1e30));
        rh.ray.time = 0.0f;
        rh.ray.mask = 0xffffffffu;
        rh.ray.id = 0;
        rh.ray.flags = 0;
        rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
        rtcIntersect1(scene_, &context, &rh);
        if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) break;
        const double t = rh.ray.tfar;
        const glm::dvec3 ng(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
        out[n++] = {t, glm::dot(ng, d) < 0.0};
        // On past this hit (a float's width further at least).
        from = std::max(static_cast<double>(std::nextafter(static_cast<float>(t), std::numeric_limits<float>::infinity())),
                        t + 1e-6 * (1.0 + std::abs(t)));
    }
    return n;
}

}  // namespace smarticles::field
