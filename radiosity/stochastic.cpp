// Stochastic Jacobi and the random-walk estimator (stochastic.h).
#include "radiosity/stochastic.h"

#include "core/error.h"
#include "core/frame.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "core/memory.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/sampling.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <numeric>  // std::gcd, std::iota
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>

namespace lambert::radiosity {

bool is_stochastic(const std::string &solver) { return solver == "stochastic-jacobi" || solver == "random-walk"; }

namespace {

constexpr double kFixedOne = 0x1p32;             // a ray's share of its patch's power, in fixed point
constexpr std::uint64_t kMaxRaysPerShot = 1ull << 30;  // keeps every patch's sum of shares below 2⁶³
constexpr std::uint64_t kBlock = 1024;            // rays (or particles) handed to Embree at once
constexpr double kUnshotStop = 1e-6;              // the incremental phase ends when this share of the emitted power is unshot
constexpr int kMaxIncremental = 10000;            // ... or after this many iterations (ρ close to 1)
constexpr int kMaxBounces = 100000;               // a random walk's longest path
constexpr double kClosedLoss = 1e-6;              // closed(): a scene whose rays are lost at most this often
// Stream tags: every stream is hash(tag, batch, iteration or particle, ...).
enum Tag : std::uint64_t { kShoot = 0x5A, kWalk = 0x3C, kOffset = 0x77 };

/// A scene whose rays are lost (escaped, back faces, obstructions) at most kClosedLoss of the time.
bool closed(std::uint64_t lost, std::uint64_t cast) { return cast > 0 && double(lost) <= kClosedLoss * double(cast); }

double scalar(const Eigen::RowVector3d &v) { return std::abs(v(0)) + std::abs(v(1)) + std::abs(v(2)); }

/// Systematic sampling of `count` items over the patches in proportion to weight[i] ≥ 0 (one
/// random offset ξ: item k lies in patch i when ⌊ξ + count · prefix_i / Σ⌋ ≤ k < ⌊ξ + count · prefix_{i+1} / Σ⌋).
struct Allocation {
    std::vector<std::uint64_t> first;  // #R + 1: patch i's items are [first[i], first[i + 1])
    double total = 0;                  // Σ weight
    std::uint64_t count = 0;
    Allocation(const std::vector<double> &weight, std::uint64_t items, double xi) : first(weight.size() + 1), count(items) {
        for (double w : weight) total += w;  // in patch order: the same sum for any thread count
        double prefix = 0;
        first[0] = 0;
        for (std::size_t i = 0; i < weight.size(); ++i) {
            prefix += weight[i];
            const double at = total > 0 ? std::floor(xi + double(items) * (prefix / total)) : 0.0;
            first[i + 1] = std::clamp<std::uint64_t>(static_cast<std::uint64_t>(std::max(0.0, at)), first[i], items);
        }
        first.back() = items;
    }
    /// The patch of item k.
    std::uint32_t patch_of(std::uint64_t k) const {
        return static_cast<std::uint32_t>(std::upper_bound(first.begin(), first.end(), k) - first.begin() - 1);
    }
};

/// The rays leaving one patch: the r-th of `count` takes a distinct cell of an nx × ny grid
/// (nx·ny ≥ count) in position and another in the square the cosine warp maps to directions:
/// cell (r + o₁) mod M and (g·r + o₂) mod M, M = nx·ny, g coprime with M near M/φ (a rank-1
/// lattice pairing, so that position and direction strata are not matched alike), o₁, o₂ from
/// the patch's key: every ray's cell is uniform over the grid, so each ray is uniform over the
/// patch and the hemisphere, and the rays of a patch never share a cell. Each ray draws four
/// numbers (the jitters) from rng and is lifted ε off the patch. The patch's geometry is set up
/// once for all its rays.
class PatchRays {
  public:
    PatchRays(const PatchMesh &mesh, std::uint32_t i, std::uint64_t count, std::uint64_t key, double epsilon)
        : i_(i), count_(count), frame_(Frame::from_normal(mesh.patches[i].normal)) {
        nx_ = std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::sqrt(double(count))));
        ny_ = (count + nx_ - 1) / nx_;
        cells_ = nx_ * ny_;
        offset_position_ = (key & 0xFFFFFFFFu) % cells_;
        offset_direction_ = (key >> 32) % cells_;
        stride_ = 1;
        if (cells_ > 2)
            for (stride_ = static_cast<std::uint64_t>(double(cells_) * 0.6180339887498949); std::gcd(stride_, cells_) != 1; ++stride_) {
            }
        corners_ = mesh.corners(i, storage_);
        lift_ = epsilon * mesh.patches[i].normal;
        // A parallelogram maps the square affinely (strata stay square), a triangle by the
        // triangle warp; anything else by the general polygon warp.
        const Point3 *v = corners_.data();
        if (corners_.size() == 4 && glm::length(v[0] + v[2] - v[1] - v[3]) <= 1e-12 * glm::length(v[2] - v[0])) kind_ = Kind::parallelogram;
        else if (corners_.size() == 3) kind_ = Kind::triangle;
    }
    Ray operator()(std::uint64_t r, Rng &rng) const {
        const Point2 up = cell((r + offset_position_) % cells_, rng), ud = cell((stride_ * r + offset_direction_) % cells_, rng);
        const Point3 *v = corners_.data();
        const Point3 x = kind_ == Kind::parallelogram ? v[0] + up.x * (v[1] - v[0]) + up.y * (v[3] - v[0])
                         : kind_ == Kind::triangle    ? warp::square_to_uniform_triangle(v[0], v[1], v[2], up)
                                                      : warp::square_to_uniform_polygon(corners_, up);
        return Ray{x + lift_, frame_.to_world(warp::square_to_cosine_hemisphere(ud)), i_};  // of unit length
    }
    std::uint64_t count() const { return count_; }

  private:
    /// A jittered point of cell c of the grid.
    Point2 cell(std::uint64_t c, Rng &rng) const {
        const double jx = rng.uniform(), jy = rng.uniform();
        return {(double(c % nx_) + jx) / double(nx_), (double(c / nx_) + jy) / double(ny_)};
    }
    enum class Kind { parallelogram, triangle, other };
    std::uint32_t i_;
    std::uint64_t count_;
    Frame frame_;
    std::uint64_t nx_ = 1, ny_ = 1, cells_ = 1, offset_position_ = 0, offset_direction_ = 0, stride_ = 1;
    std::array<Point3, 4> storage_;
    std::span<const Point3> corners_;
    Vector3 lift_;
    Kind kind_ = Kind::other;
};

/// What the rays of one pass delivered, per patch and channel, as fixed-point shares (atomic
/// integer sums: the same for any order of the rays).
class Tally {
  public:
    explicit Tally(std::size_t n) : acc_(3 * n, 0) {}
    void add(std::uint32_t j, const std::array<std::int64_t, 3> &share) {
        for (int c = 0; c < 3; ++c)
            if (share[c]) std::atomic_ref<std::int64_t>(acc_[3 * j + c]).fetch_add(share[c], std::memory_order_relaxed);
    }
    void lose(std::uint64_t rays) { lost_.fetch_add(rays, std::memory_order_relaxed); }
    void cast(std::uint64_t rays) { cast_.fetch_add(rays, std::memory_order_relaxed); }
    /// The power delivered (each unit share worth `unit`), and reset.
    Radiosity take(double unit) {
        Radiosity out(static_cast<Eigen::Index>(acc_.size() / 3), 3);
        for (std::size_t k = 0; k < acc_.size(); ++k) out(static_cast<Eigen::Index>(k / 3), static_cast<Eigen::Index>(k % 3)) = double(acc_[k]) * unit / kFixedOne;
        std::fill(acc_.begin(), acc_.end(), 0);
        return out;
    }
    std::uint64_t lost() const { return lost_.load(); }
    std::uint64_t cast() const { return cast_.load(); }

  private:
    std::vector<std::int64_t> acc_;
    std::atomic<std::uint64_t> lost_{0}, cast_{0};
};

std::array<std::int64_t, 3> fixed_share(const Eigen::RowVector3d &ratio) {
    return {std::llround(ratio(0) * kFixedOne), std::llround(ratio(1) * kFixedOne), std::llround(ratio(2) * kFixedOne)};
}

class Solver {
  public:
    Solver(const PatchMesh &mesh, const Visibility &visibility, const StochasticOptions &o)
        : mesh_(mesh), vis_(visibility), o_(o), n_(mesh.radiating_patches), tally_(n_) {
        rho_.resize(n_, 3), E_.resize(n_, 3), area_.resize(n_);
        for (std::uint32_t i = 0; i < n_; ++i) {
            const Material &m = mesh.surfaces[mesh.patches[i].surface].material;
            for (int c = 0; c < 3; ++c) rho_(i, c) = m.rho[c], E_(i, c) = m.E[c];
            area_(i) = mesh.patches[i].area;
        }
        emitted_ = E_.array().colwise() * area_.array();
        double a = 0, ar = 0;
        for (std::uint32_t i = 0; i < n_; ++i) a += area_(i), ar += area_(i) * rho_.row(i).maxCoeff();
        mean_rho_ = a > 0 ? ar / a : 0;
    }

    /// Rays leave the patches in proportion to |power| (summed over channels), each carrying its
    /// patch's power / its expected number of rays; returns the power each patch receives
    /// (before its ρ). Batch and iteration name the pass's streams.
    Radiosity shoot(const Radiosity &power, std::uint64_t rays, std::uint64_t batch, std::uint64_t iteration, Progress &progress) {
        rays = std::clamp<std::uint64_t>(rays, 1, kMaxRaysPerShot);
        std::vector<double> weight(n_);
        std::vector<std::array<std::int64_t, 3>> share(n_);
        for (std::uint32_t i = 0; i < n_; ++i) {
            weight[i] = scalar(power.row(i));
            if (weight[i] > 0) share[i] = fixed_share(power.row(i) / weight[i]);
        }
        Rng offset(o_.seed, hash(kOffset, batch, iteration));
        const Allocation alloc(weight, rays, offset.uniform());
        if (!(alloc.total > 0)) return Radiosity::Zero(n_, 3);
        const double epsilon = vis_.epsilon();
        tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, rays, kBlock), [&](const auto &range) {
            check_interrupt();  // Ctrl-C: Interrupted leaves the parallel loop, nothing is written
            thread_local std::vector<Ray> batch_rays;
            thread_local std::vector<Hit> hits;
            batch_rays.clear();
            // The block's rays, a run of them per patch (the patches in order: a binary search
            // for the first, then steps to the next patch with rays).
            std::uint32_t i = alloc.patch_of(range.begin());
            for (std::uint64_t k = range.begin(); k < range.end(); ++i) {
                if (alloc.first[i + 1] <= k) continue;
                const std::uint64_t stream = hash(kShoot, batch, iteration, i), end = std::min(range.end(), alloc.first[i + 1]);
                const PatchRays patch(mesh_, i, alloc.first[i + 1] - alloc.first[i], mix64(stream), epsilon);
                Rng rng(o_.seed, stream);
                if (k > alloc.first[i]) rng.advance(4 * (k - alloc.first[i]));
                for (; k < end; ++k) batch_rays.push_back(patch(k - alloc.first[i], rng));
            }
            hits.resize(batch_rays.size());
            vis_.closest_hits(batch_rays, hits);
            std::uint64_t lost = 0;
            for (std::size_t r = 0; r < hits.size(); ++r) {
                const std::uint32_t j = hits[r].patch;
                if (j < n_ && glm::dot(batch_rays[r].direction, mesh_.patches[j].normal) < 0) tally_.add(j, share[batch_rays[r].from_patch]);
                else ++lost;
            }
            tally_.lose(lost), tally_.cast(hits.size());
            progress.advance(hits.size());
        }, tbb::simple_partitioner());
        return tally_.take(alloc.total / double(rays));
    }

    struct Batch {
        Radiosity B, H;  // per patch
    };

    /// One batch of stochastic Jacobi.
    Batch jacobi_batch(std::uint64_t batch, std::uint64_t budget, Progress &progress) {
        // Incremental: shoot the unshot power, rays in proportion to it, until 10⁻⁶ is left.
        Radiosity P = emitted_, unshot = emitted_;
        const double S0 = power_scalar(emitted_);
        const double base = std::max(1.0, o_.incremental_share * double(budget) * (1 - mean_rho_));  // rays for the emitted power
        const std::uint64_t cast_before = tally_.cast();
        int k = 0;
        double S = S0;
        for (; k < kMaxIncremental && S > kUnshotStop * S0; ++k) {
            const auto rays = static_cast<std::uint64_t>(std::max(64.0, std::round(base * S / S0)));
            unshot = rho_.cwiseProduct(shoot(unshot, rays, batch, std::uint64_t(k), progress));
            P += unshot;
            S = power_scalar(unshot);
        }
        if (batch == 0) {
            incremental_iterations_ = k;
            const std::uint64_t cast = tally_.cast() - cast_before;
            closed_ = closed(tally_.lost(), cast);
            use_cv_ = o_.control_variate && closed_;
        }
        if (S > 1e-3 * S0) truncated_ = true;
        // Regular: P ← Φ_E + ρ × shoot(P̄), P̄ the running average of the regular iterations.
        const std::uint64_t used = tally_.cast() - cast_before;
        const std::uint64_t rest = std::max(budget > used ? budget - used : 0, budget / 4);
        const int K = std::max(1, o_.regular_iterations);
        const auto rays = std::max<std::uint64_t>(1, rest / std::uint64_t(K));
        Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
        if (use_cv_) c = median_radiosity(P);
        if (batch == 0) control_variate_ = RGB(c(0), c(1), c(2));
        const Radiosity cA = area_ * c;  // n × 3
        Radiosity sum = Radiosity::Zero(n_, 3), source = P, received_sum = Radiosity::Zero(n_, 3);
        for (int r = 1; r <= K; ++r) {
            const Radiosity received = shoot(source - cA, rays, batch, std::uint64_t(kMaxIncremental + r), progress) + cA;
            received_sum += received;
            sum += emitted_ + rho_.cwiseProduct(received);
            source = sum / double(r);
        }
        return {(sum / double(K)).array().colwise() / area_.array(), (received_sum / double(K)).array().colwise() / area_.array()};
    }

    /// One batch of the random walk.
    Batch walk_batch(std::uint64_t batch, std::uint64_t budget, Progress &progress) {
        const auto particles = std::clamp<std::uint64_t>(static_cast<std::uint64_t>(double(budget) * (1 - mean_rho_)), 1, kMaxRaysPerShot);
        std::vector<double> weight(n_);
        std::vector<Eigen::RowVector3d> ratio(n_, Eigen::RowVector3d::Zero());
        for (std::uint32_t i = 0; i < n_; ++i) {
            weight[i] = scalar(emitted_.row(i));
            if (weight[i] > 0) ratio[i] = emitted_.row(i) / weight[i];
        }
        Rng offset(o_.seed, hash(kOffset, batch, kWalk));
        const Allocation alloc(weight, particles, offset.uniform());
        const double epsilon = vis_.epsilon();
        tbb::parallel_for(tbb::blocked_range<std::uint64_t>(0, particles, kBlock), [&](const auto &range) {
            check_interrupt();
            struct Particle {
                Rng rng;
                Eigen::RowVector3d w;
            };
            std::vector<Particle> alive;
            std::vector<Ray> rays;
            std::vector<Hit> hits;
            // The block's particles, a run of them per emitter (set up once per run, as in shoot).
            std::uint32_t i = alloc.patch_of(range.begin());
            for (std::uint64_t k = range.begin(); k < range.end(); ++i) {
                if (alloc.first[i + 1] <= k) continue;
                const PatchRays patch(mesh_, i, alloc.first[i + 1] - alloc.first[i], mix64(hash(kWalk, batch, i, ~0ull)), epsilon);
                for (const std::uint64_t end = std::min(range.end(), alloc.first[i + 1]); k < end; ++k) {
                    Rng rng(o_.seed, hash(kWalk, batch, k));
                    rays.push_back(patch(k - alloc.first[i], rng));
                    alive.push_back({rng, ratio[i]});
                }
            }
            std::uint64_t cast = 0, lost = 0;
            std::array<Point3, 4> corners;
            for (int bounce = 0; !rays.empty() && bounce < kMaxBounces; ++bounce) {
                hits.resize(rays.size());
                vis_.closest_hits(rays, hits);
                cast += rays.size();
                std::size_t kept = 0;
                for (std::size_t r = 0; r < rays.size(); ++r) {
                    const std::uint32_t j = hits[r].patch;
                    const Patch *p = j < n_ ? &mesh_.patches[j] : nullptr;
                    if (!p || glm::dot(rays[r].direction, p->normal) >= 0) {
                        ++lost;
                        continue;
                    }
                    Particle &q = alive[r];
                    tally_.add(j, fixed_share(q.w));  // the collision estimator scores what arrives
                    const double survive = rho_.row(j).maxCoeff();
                    if (!(q.rng.uniform() < survive)) continue;  // absorbed
                    q.w = q.w.cwiseProduct(rho_.row(j)) / survive;
                    // The walk of the discrete system (constant radiosity over each patch, as the
                    // matrix and stochastic Jacobi have it): the particle leaves j from a uniform
                    // point of j, not from where it arrived (that would be the continuous
                    // solution's walk, the path tracer's).
                    const Point2 u{q.rng.uniform(), q.rng.uniform()}, v{q.rng.uniform(), q.rng.uniform()};
                    const Point3 x = warp::square_to_uniform_polygon(mesh_.corners(j, corners), v);
                    const Vector3 d = Frame::from_normal(p->normal).to_world(warp::square_to_cosine_hemisphere(u));
                    rays[kept] = Ray{x + epsilon * p->normal, d, j};  // d of unit length
                    alive[kept] = q;
                    ++kept;
                }
                rays.resize(kept);
                alive.erase(alive.begin() + static_cast<std::ptrdiff_t>(kept), alive.end());
            }
            if (!rays.empty()) truncated_ = true;
            tally_.lose(lost), tally_.cast(cast);
            progress.advance(cast);
        }, tbb::simple_partitioner());
        if (batch == 0) closed_ = closed(tally_.lost(), tally_.cast());
        const Radiosity received = tally_.take(alloc.total / double(particles));
        return {(emitted_ + rho_.cwiseProduct(received)).array().colwise() / area_.array(), received.array().colwise() / area_.array()};
    }

    StochasticSolution run() {
        const auto start = std::chrono::steady_clock::now();
        StochasticSolution s;
        s.method = o_.method;
        const std::uint64_t budget = o_.rays > 0 ? o_.rays : std::max<std::uint64_t>(kDefaultRaysPerPatch * n_, 1ull << 22);
        const int min_batches = std::max(2, o_.batches);
        s.rays_per_batch = std::max<std::uint64_t>(1, budget / std::uint64_t(min_batches));
        s.target_error = o_.target_error;
        Radiosity mean = Radiosity::Zero(n_, 3), m2 = Radiosity::Zero(n_, 3), H = Radiosity::Zero(n_, 3);  // Welford, batch by batch
        const int limit = o_.target_error > 0 ? std::max(min_batches, o_.max_batches) : min_batches;
        for (int b = 0; b < limit; ++b) {
            char label[128];
            const int at = std::snprintf(label, sizeof label, "%s batch %d", o_.method.c_str(), b + 1);
            if (o_.target_error <= 0) std::snprintf(label + at, sizeof label - std::size_t(at), "/%d", min_batches);
            if (b >= 2) std::snprintf(label + std::strlen(label), sizeof label - std::strlen(label), ", error %.3g%%", 100 * s.error_estimate);
            Progress progress(label, s.rays_per_batch, o_.progress);
            progress.show_rate("rays", 1);
            const Batch batch = o_.method == "random-walk" ? walk_batch(std::uint64_t(b), s.rays_per_batch, progress)
                                                           : jacobi_batch(std::uint64_t(b), s.rays_per_batch, progress);
            progress.finish();
            const Radiosity &B = batch.B;
            H += (batch.H - H) / double(b + 1);
            const Radiosity delta = B - mean;
            mean += delta / double(b + 1);
            m2 += delta.cwiseProduct(B - mean);
            s.batches = b + 1;
            if (s.batches >= 2) {
                s.error_estimate = relative_error(mean, m2 / (double(s.batches) * double(s.batches - 1)));
                s.record.residuals.push_back(s.error_estimate);
            }
            if (o_.target_error > 0 && s.batches >= min_batches && s.error_estimate <= o_.target_error) break;
        }
        s.B = mean;
        s.H = H;
        s.stderr_B = (m2 / (double(s.batches) * double(s.batches - 1))).cwiseSqrt();
        for (std::uint32_t i = 0; i < n_; ++i)
            if (rho_.row(i).maxCoeff() > 0 && s.stderr_B.row(i).maxCoeff() == 0) ++s.unreached;
        s.rays = tally_.cast();
        s.lost_share = s.rays > 0 ? double(tally_.lost()) / double(s.rays) : 0;
        s.closed = closed_;
        s.control_variate = control_variate_;
        s.incremental_iterations = incremental_iterations_;
        s.record.solver = o_.method;
        s.record.iterations = s.batches;
        s.record.converged = !truncated_ && (o_.target_error <= 0 || s.error_estimate <= o_.target_error);
        s.record.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        s.peak_bytes = peak_resident_bytes();
        return s;
    }

  private:
    double power_scalar(const Radiosity &P) const {
        double s = 0;
        for (std::uint32_t i = 0; i < n_; ++i) s += scalar(P.row(i));
        return s;
    }
    /// The area-weighted median of B = P / A, per channel.
    Eigen::RowVector3d median_radiosity(const Radiosity &P) const {
        Eigen::RowVector3d c;
        std::vector<std::uint32_t> order(n_);
        const double half = 0.5 * area_.sum();
        for (int ch = 0; ch < 3; ++ch) {
            std::iota(order.begin(), order.end(), 0u);
            auto B = [&](std::uint32_t i) { return P(i, ch) / area_(i); };
            std::sort(order.begin(), order.end(), [&](std::uint32_t a, std::uint32_t b) { return B(a) < B(b) || (B(a) == B(b) && a < b); });
            double acc = 0;
            c(ch) = 0;
            for (std::uint32_t i : order)
                if ((acc += area_(i)) >= half) {
                    c(ch) = B(i);
                    break;
                }
        }
        return c;
    }
    /// sqrt(Σ A σ² / Σ A B²) over patches and channels.
    double relative_error(const Radiosity &B, const Radiosity &variance) const {
        double num = 0, den = 0;
        for (std::uint32_t i = 0; i < n_; ++i) num += area_(i) * variance.row(i).sum(), den += area_(i) * B.row(i).squaredNorm();
        return den > 0 ? std::sqrt(num / den) : 0;
    }

    const PatchMesh &mesh_;
    const Visibility &vis_;
    const StochasticOptions &o_;
    const std::uint32_t n_;
    Radiosity rho_, E_, emitted_;
    Eigen::VectorXd area_;
    double mean_rho_ = 0;
    Tally tally_;
    int incremental_iterations_ = 0;
    bool closed_ = false, use_cv_ = false;
    std::atomic<bool> truncated_{false};
    RGB control_variate_{0.0};
};

}  // namespace

StochasticSolution solve_stochastic(const PatchMesh &mesh, const Visibility &visibility, const StochasticOptions &options) {
    if (!is_stochastic(options.method))
        throw InputError("--solver", "unknown stochastic solver '" + options.method + "' (expected stochastic-jacobi or random-walk)");
    if (mesh.radiating_patches == 0) throw InputError("scene", "no radiating patch to solve for");
    reset_peak_resident();
    Solver solver(mesh, visibility, options);
    std::optional<tbb::global_control> threads;
    if (options.threads > 0) threads.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(options.threads));
    return solver.run();
}

EnergyBalance energy_balance(const StochasticSolution &s, const PatchMesh &mesh, double square_meters_per_unit2) {
    EnergyBalance e;
    for (std::uint32_t i = 0; i < mesh.radiating_patches; ++i) {
        const Patch &p = mesh.patches[i];
        const Material &m = mesh.surfaces[p.surface].material;
        for (int c = 0; c < 3; ++c) {
            e.emitted[c] += square_meters_per_unit2 * p.area * m.E[c];
            e.absorbed[c] += square_meters_per_unit2 * p.area * (1 - m.rho[c]) * s.H(i, c);
        }
    }
    e.escaped = e.emitted - e.absorbed;
    return e;
}

}  // namespace lambert::radiosity
