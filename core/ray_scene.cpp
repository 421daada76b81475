// The only translation unit that includes Embree.
#include "core/ray_scene.h"

#include "core/fp_traps.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <mutex>
#include <vector>
#include <stdexcept>
#include <string>

namespace lambert {

namespace {
// Embree reports errors through one device callback. Exceptions must not unwind through
// Embree's C frames, so the callback records the first message and the caller throws.
struct DeviceErrors {
    std::mutex mutex;
    std::string first;
};

void on_device_error(void *user, RTCError code, const char *message) {
    auto *errors = static_cast<DeviceErrors *>(user);
    std::lock_guard lock(errors->mutex);
    if (errors->first.empty())
        errors->first = "Embree error " + std::to_string(static_cast<int>(code)) + ": " + (message ? message : "");
}
// The query context: Embree's, followed by the patches whose hits are ignored, either for the
// one ray of a single query or, for a stream (rtcIntersect1M/rtcOccluded1M), two per ray
// indexed by the ray's id.
struct QueryContext {
    RTCIntersectContext context;
    std::uint32_t ignore_a = kNoPatch, ignore_b = kNoPatch;
    const std::uint32_t *per_ray = nullptr;
};

void ignore_named_patches(const RTCFilterFunctionNArguments *args) {
    const auto *query = reinterpret_cast<const QueryContext *>(args->context);
    for (unsigned k = 0; k < args->N; ++k) {
        if (args->valid[k] == 0) continue;
        const std::uint32_t prim = RTCHitN_primID(args->hit, args->N, k);
        std::uint32_t a = query->ignore_a, b = query->ignore_b;
        if (query->per_ray) {
            const std::uint32_t id = RTCRayN_id(args->ray, args->N, k);
            a = query->per_ray[2 * id];
            b = query->per_ray[2 * id + 1];
        }
        if (prim == a || prim == b) args->valid[k] = 0;
    }
}

QueryContext make_context(std::uint32_t a, std::uint32_t b) {
    QueryContext q;
    rtcInitIntersectContext(&q.context);
    if (a != kNoPatch || b != kNoPatch) q.context.filter = ignore_named_patches;
    q.ignore_a = a;
    q.ignore_b = b;
    return q;
}

constexpr std::size_t kStream = 256;  // rays per rtcIntersect1M / rtcOccluded1M call

void set_ray(RTCRay &ray, const Point3 &o, const Vector3 &d, float tnear, float tfar, unsigned id, float time) {
    ray.org_x = static_cast<float>(o.x);
    ray.org_y = static_cast<float>(o.y);
    ray.org_z = static_cast<float>(o.z);
    ray.dir_x = static_cast<float>(d.x);
    ray.dir_y = static_cast<float>(d.y);
    ray.dir_z = static_cast<float>(d.z);
    ray.tnear = tnear;
    ray.tfar = tfar;
    ray.time = time;
    ray.mask = 0xFFFFFFFFu;
    ray.id = id;
    ray.flags = 0;
}
}  // namespace

struct RayScene::Impl {
    DeviceErrors errors;
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;

    void throw_if_error() {
        std::lock_guard lock(errors.mutex);
        if (!errors.first.empty()) throw std::runtime_error(errors.first);
    }
    ~Impl() {
        [[maybe_unused]] const FpTrapsOff fp_guard;
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
};

bool Motion::moving() const {
    if (!(close > open)) return false;
    for (const Vector3 &v : vertex_velocity)
        if (v != Vector3(0.0)) return true;
    return false;
}

float RayScene::embree_time(double seconds) const {
    return static_cast<float>(std::clamp((seconds - open_) * inverse_duration_, 0.0, 1.0));
}

RayScene::RayScene(std::span<const Point3> vertices, std::span<const std::array<std::uint32_t, 4>> patches, const Motion &motion)
    : impl_(std::make_unique<Impl>()), patch_count_(patches.size()) {
    [[maybe_unused]] const FpTrapsOff fp_guard;
    const bool moving = motion.moving();
    if (moving && motion.vertex_velocity.size() != vertices.size())
        throw std::invalid_argument("RayScene: one velocity per vertex expected");
    auto position = [&](std::size_t i, double t) { return moving ? vertices[i] + t * motion.vertex_velocity[i] : vertices[i]; };
    Point3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (std::size_t i = 0; i < vertices.size(); ++i)
        for (const double t : {motion.open, motion.close}) {
            const Point3 v = position(i, t);
            lo = glm::min(lo, v), hi = glm::max(hi, v);
        }
    if (moving) open_ = motion.open, inverse_duration_ = 1.0 / (motion.close - motion.open);
    const double diagonal = vertices.empty() ? 0.0 : glm::length(hi - lo);
    epsilon_ = diagonal > 0 ? 1e-5 * diagonal : 1e-9;
    if (diagonal > 0) center_ = 0.5 * (lo + hi), scale_ = 1.0 / diagonal;

    impl_->device = rtcNewDevice(nullptr);
    if (!impl_->device) throw std::runtime_error("Embree: cannot create device");
    rtcSetDeviceErrorFunction(impl_->device, on_device_error, &impl_->errors);
    impl_->scene = rtcNewScene(impl_->device);
    rtcSetSceneBuildQuality(impl_->scene, RTC_BUILD_QUALITY_HIGH);
    // Robust (watertight) traversal: a ray through a shared edge hits one of its two patches.
    rtcSetSceneFlags(impl_->scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION | RTC_SCENE_FLAG_ROBUST);

    RTCGeometry geometry = rtcNewGeometry(impl_->device, RTC_GEOMETRY_TYPE_QUAD);
    const unsigned steps = moving ? 2 : 1;  // motion: the geometry at the shutter's open and close
    if (moving) rtcSetGeometryTimeStepCount(geometry, steps);
    for (unsigned step = 0; step < steps; ++step) {
        auto *vb = static_cast<float *>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, step,
                                                                RTC_FORMAT_FLOAT3, 3 * sizeof(float), vertices.size()));
        impl_->throw_if_error();
        const double t = moving ? (step == 0 ? motion.open : motion.close) : 0.0;
        for (std::size_t i = 0; i < vertices.size(); ++i) {
            const Point3 v = (position(i, t) - center_) * scale_;
            vb[3 * i + 0] = static_cast<float>(v.x);
            vb[3 * i + 1] = static_cast<float>(v.y);
            vb[3 * i + 2] = static_cast<float>(v.z);
        }
    }
    auto *ib = static_cast<std::uint32_t *>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT4, 4 * sizeof(std::uint32_t), patches.size()));
    impl_->throw_if_error();
    for (std::size_t i = 0; i < patches.size(); ++i)
        for (int k = 0; k < 4; ++k) ib[4 * i + k] = patches[i][k];
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(impl_->scene, geometry);
    rtcReleaseGeometry(geometry);
    rtcCommitScene(impl_->scene);
    impl_->throw_if_error();
}

RayScene::~RayScene() = default;

std::optional<Hit> RayScene::intersect(const Point3 &origin, const Vector3 &direction, double t_max,
                                       std::uint32_t ignore, double time) const {
    [[maybe_unused]] const FpTrapsOff fp_guard;
    QueryContext query = make_context(ignore, kNoPatch);
    RTCRayHit rh;
    set_ray(rh.ray, (origin - center_) * scale_, direction, ignore == kNoPatch ? static_cast<float>(epsilon_ * scale_) : 0.f,  // see the header
            static_cast<float>(t_max * scale_), 0, embree_time(time));
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(impl_->scene, &query.context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
    const double t = rh.ray.tfar / scale_;
    return Hit{rh.hit.primID, t, origin + t * direction};
}

bool RayScene::occluded(const Point3 &from, const Point3 &to, std::uint32_t from_patch, std::uint32_t to_patch,
                        double time) const {
    [[maybe_unused]] const FpTrapsOff fp_guard;
    const Vector3 d = to - from;
    const double length = glm::length(d);
    if (length <= 2.0 * epsilon_) return false;
    QueryContext query = make_context(from_patch, to_patch);
    RTCRay ray;
    set_ray(ray, (from - center_) * scale_, d / length, from_patch == kNoPatch ? static_cast<float>(epsilon_ * scale_) : 0.f,  // see the header
            static_cast<float>((to_patch == kNoPatch ? length - epsilon_ : length) * scale_), 0, embree_time(time));
    rtcOccluded1(impl_->scene, &query.context, &ray);
    return ray.tfar < 0.f;  // Embree sets tfar to −∞ on a hit
}

// Batches go to Embree as streams of up to kStream rays, with the same conventions as the
// single queries above.
void RayScene::closest_hits(std::span<const Ray> rays, std::span<Hit> out) const {
    [[maybe_unused]] const FpTrapsOff fp_guard;
    thread_local std::vector<RTCRayHit> stream;
    thread_local std::vector<std::uint32_t> ignore;
    stream.resize(kStream);
    ignore.resize(2 * kStream);
    for (std::size_t base = 0; base < rays.size(); base += kStream) {
        const std::size_t n = std::min(kStream, rays.size() - base);
        bool named = false;
        for (std::size_t k = 0; k < n; ++k) {
            const Ray &r = rays[base + k];
            set_ray(stream[k].ray, (r.origin - center_) * scale_, r.direction, r.from_patch == kNoPatch ? static_cast<float>(epsilon_ * scale_) : 0.f,
                    std::numeric_limits<float>::infinity(), static_cast<unsigned>(k), embree_time(r.time));
            stream[k].hit.geomID = RTC_INVALID_GEOMETRY_ID;
            stream[k].hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
            ignore[2 * k] = r.lifted ? kNoPatch : r.from_patch;
            ignore[2 * k + 1] = kNoPatch;
            named |= r.from_patch != kNoPatch && !r.lifted;
        }
        QueryContext query = make_context(kNoPatch, kNoPatch);
        if (named) query.context.filter = ignore_named_patches, query.per_ray = ignore.data();
        rtcIntersect1M(impl_->scene, &query.context, stream.data(), static_cast<unsigned>(n), sizeof(RTCRayHit));
        for (std::size_t k = 0; k < n; ++k) {
            const RTCRayHit &h = stream[k];
            if (h.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
                out[base + k] = Hit{};
            } else {
                const double t = h.ray.tfar / scale_;
                out[base + k] = Hit{h.hit.primID, t, rays[base + k].origin + t * rays[base + k].direction};
            }
        }
    }
}

void RayScene::occluded(std::span<const Segment> segments, std::span<std::uint8_t> out) const {
    [[maybe_unused]] const FpTrapsOff fp_guard;
    thread_local std::vector<RTCRay> stream;
    thread_local std::vector<std::uint32_t> ignore;
    thread_local std::vector<std::uint8_t> active;
    stream.resize(kStream);
    ignore.resize(2 * kStream);
    active.resize(kStream);
    for (std::size_t base = 0; base < segments.size(); base += kStream) {
        const std::size_t n = std::min(kStream, segments.size() - base);
        bool named = false;
        for (std::size_t k = 0; k < n; ++k) {
            const Segment &s = segments[base + k];
            const Vector3 d = s.to - s.from;
            const double length = glm::length(d);
            active[k] = length > 2.0 * epsilon_;
            const Vector3 dir = active[k] ? d / length : Vector3(0, 0, 1);
            const float tnear = s.from_patch == kNoPatch ? static_cast<float>(epsilon_ * scale_) : 0.f;
            const float tfar = active[k] ? static_cast<float>((s.to_patch == kNoPatch ? length - epsilon_ : length) * scale_) : -1.f;
            set_ray(stream[k], (s.from - center_) * scale_, dir, tnear, tfar, static_cast<unsigned>(k), embree_time(s.time));
            ignore[2 * k] = s.from_patch;
            ignore[2 * k + 1] = s.to_patch;
            named |= s.from_patch != kNoPatch || s.to_patch != kNoPatch;
        }
        QueryContext query = make_context(kNoPatch, kNoPatch);
        if (named) query.context.filter = ignore_named_patches, query.per_ray = ignore.data();
        rtcOccluded1M(impl_->scene, &query.context, stream.data(), static_cast<unsigned>(n), sizeof(RTCRay));
        for (std::size_t k = 0; k < n; ++k) out[base + k] = active[k] && stream[k].tfar < 0.f ? 1 : 0;
    }
}

}  // namespace lambert
