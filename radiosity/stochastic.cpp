// Stochastic Jacobi and the random-walk estimator (stochastic.h).
#include "radiosity/stochastic.h"

#include "core/check.h"
#include "core/error.h"
#include "core/frame.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "core/memory.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/sampling.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <numeric>  // std::gcd
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <utility>  // std::exchange, std::pair
#include <vector>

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
constexpr std::size_t kPatchBlock = 4096;         // patches per block of the loops and sums over patches
// Stream tags: every stream is hash(tag, batch, iteration or particle, ...).
enum Tag : std::uint64_t { kShoot = 0x5A, kWalk = 0x3C, kOffset = 0x77 };

/// A scene whose rays are lost (escaped, back faces, obstructions) at most kClosedLoss of the time.
bool closed(std::uint64_t lost, std::uint64_t cast) { return cast > 0 && double(lost) <= kClosedLoss * double(cast); }

double scalar(const Eigen::RowVector3d &v) { return std::abs(v(0)) + std::abs(v(1)) + std::abs(v(2)); }

/// f(i) for i in [0, n), in parallel over blocks of patches (for work per patch that is
/// independent of the other patches: the same result for any thread count).
template <class F> void parallel_over(std::size_t n, const F &f) {
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, kPatchBlock), [&](const auto &range) {
        for (std::size_t i = range.begin(); i < range.end(); ++i) f(i);
    });
}

/// Σ f(i) over [0, n): each fixed block of patches summed in order, then the blocks in order
/// (the same sum for any thread count).
template <class F> double sum_over(std::size_t n, const F &f) {
    std::vector<double> partial((n + kPatchBlock - 1) / kPatchBlock, 0.0);
    tbb::parallel_for(std::size_t(0), partial.size(), [&](std::size_t b) {
        for (std::size_t i = b * kPatchBlock, end = std::min(n, i + kPatchBlock); i < end; ++i) partial[b] += f(i);
    });
    double s = 0;
    for (double x : partial) s += x;
    return s;
}

/// Systematic sampling of `count` items over sources (patches, or a sparse set of them) in
/// proportion to weight[m] ≥ 0, with one random offset ξ: item k belongs to source m when
/// ⌊ξ + count · prefix_m / Σ⌋ ≤ k < ⌊ξ + count · prefix_{m+1} / Σ⌋. The prefix sums run in
/// fixed blocks (each block's sum in order, then the blocks' in order), so they are the same
/// for any thread count, and nondecreasing: a block's running sum starts from the sum of the
/// blocks before it, whose last term is that block's total.
class Allocation {
  public:
    std::vector<std::uint64_t> first;  // sources + 1: source m's items are [first[m], first[m + 1])
    double total = 0;                  // Σ weight
    std::uint64_t count = 0;

    void build(const std::vector<double> &weight, std::uint64_t items, double xi) {
        const std::size_t n = weight.size(), blocks = (n + kPatchBlock - 1) / kPatchBlock;
        first.resize(n + 1);
        base_.assign(blocks + 1, 0.0);
        count = items;
        tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
            double s = 0;
            for (std::size_t i = b * kPatchBlock, end = std::min(n, i + kPatchBlock); i < end; ++i) s += weight[i];
            base_[b + 1] = s;
        });
        for (std::size_t b = 0; b < blocks; ++b) base_[b + 1] += base_[b];
        total = base_[blocks];
        first[0] = 0;
        tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
            double local = 0;
            for (std::size_t i = b * kPatchBlock, end = std::min(n, i + kPatchBlock); i < end; ++i) {
                local += weight[i];
                const double at = total > 0 ? std::floor(xi + double(items) * ((base_[b] + local) / total)) : 0.0;
                first[i + 1] = std::min<std::uint64_t>(static_cast<std::uint64_t>(std::max(0.0, at)), items);
            }
        });
        first.back() = items;
        for (std::size_t i = 0; i < n; ++i) DCHECK_LE(first[i], first[i + 1]);  // nondecreasing prefix sums
    }
    /// The source of item k.
    std::uint32_t source_of(std::uint64_t k) const {
        return static_cast<std::uint32_t>(std::upper_bound(first.begin(), first.end(), k) - first.begin() - 1);
    }
    /// The source of item k, given that it is source i or later (a few steps, then a search).
    std::uint32_t source_of(std::uint64_t k, std::uint32_t i) const {
        for (int step = 0; step < 4; ++step, ++i)
            if (first[i + 1] > k) return i;
        return static_cast<std::uint32_t>(std::upper_bound(first.begin() + i, first.end(), k) - first.begin() - 1);
    }

  private:
    std::vector<double> base_;  // the blocks' prefix sums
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
        kind_ = kind_of(corners_);
        lift_ = epsilon * mesh.patches[i].normal;
    }
    Ray operator()(std::uint64_t r, Rng &rng) const {
        const Point2 up = cell((r + offset_position_) % cells_, rng), ud = cell((stride_ * r + offset_direction_) % cells_, rng);
        return Ray{point(corners_, kind_, up) + lift_, frame_.to_world(warp::square_to_cosine_hemisphere(ud)), i_, true};  // unit, lifted
    }
    std::uint64_t count() const { return count_; }

    /// A parallelogram maps the square affinely (strata stay square), a triangle by the
    /// triangle warp; anything else by the general polygon warp.
    enum class Kind { parallelogram, triangle, other };
    static Kind kind_of(std::span<const Point3> corners) {
        const Point3 *v = corners.data();
        if (corners.size() == 4 && glm::length(v[0] + v[2] - v[1] - v[3]) <= 1e-12 * glm::length(v[2] - v[0])) return Kind::parallelogram;
        return corners.size() == 3 ? Kind::triangle : Kind::other;
    }
    /// The uniform point of the polygon that u ∈ [0,1)² maps to.
    static Point3 point(std::span<const Point3> corners, Kind kind, Point2 u) {
        const Point3 *v = corners.data();
        return kind == Kind::parallelogram ? v[0] + u.x * (v[1] - v[0]) + u.y * (v[3] - v[0])
               : kind == Kind::triangle    ? warp::square_to_uniform_triangle(v[0], v[1], v[2], u)
                                           : warp::square_to_uniform_polygon(corners, u);
    }

  private:
    /// A jittered point of cell c of the grid.
    Point2 cell(std::uint64_t c, Rng &rng) const {
        const double jx = rng.uniform(), jy = rng.uniform();
        return {(double(c % nx_) + jx) / double(nx_), (double(c / nx_) + jy) / double(ny_)};
    }
    std::uint32_t i_;
    std::uint64_t count_;
    Frame frame_;
    std::uint64_t nx_ = 1, ny_ = 1, cells_ = 1, offset_position_ = 0, offset_direction_ = 0, stride_ = 1;
    std::array<Point3, 4> storage_;
    std::span<const Point3> corners_;
    Vector3 lift_;
    Kind kind_ = Kind::other;
};

/// Power on a set of patches, in increasing patch order: the incremental phase's unshot power,
/// nonzero only where the last pass's rays arrived (so its passes cost O(rays), not O(n)).
struct SparsePower {
    std::vector<std::uint32_t> patch;
    std::vector<Eigen::RowVector3d> power;
    std::size_t size() const { return patch.size(); }
};

/// What the rays of one pass delivered, per patch and channel, as fixed-point shares (integer
/// sums: the same for any order of the rays), and which patches they reached (a bitmap, so that
/// a sparse pass finds them in O(n/64) words, in patch order). Each thread scores into its own
/// arrays (Scores), without atomics: the hits land anywhere, and a locked add on a cache line
/// that is not there stalls every load after it. The price is 24 bytes per patch per thread.
class Tally {
  public:
    class Scores {
      public:
        explicit Scores(std::size_t n) : acc_(3 * n, 0), reached_((n + 63) / 64, 0) {}
        void add(std::uint32_t j, const std::array<std::int64_t, 3> &share) {
            for (std::size_t c = 0; c < 3; ++c) acc_[3 * std::size_t(j) + c] += share[c];
            reached_[j / 64] |= 1ull << (j % 64);
        }

      private:
        friend class Tally;
        std::vector<std::int64_t> acc_;
        std::vector<std::uint64_t> reached_;
    };

    explicit Tally(std::size_t n) : n_(n), words_((n + 63) / 64), scores_([n] { return Scores(n); }) {}
    /// The calling thread's scores.
    Scores &local() { return scores_.local(); }
    void lose(std::uint64_t rays) { lost_.fetch_add(rays, std::memory_order_relaxed); }
    void cast(std::uint64_t rays) { cast_.fetch_add(rays, std::memory_order_relaxed); }

    /// f(i, the power delivered to i) for every patch i (each unit share worth `unit`), in
    /// parallel (f must touch patch i's data only); then reset.
    template <class F> void drain_all(double unit, const F &f) {
        parallel_over(n_, [&](std::size_t i) { f(i, drain(i, unit)); });
        for (Scores &s : scores_) std::fill(s.reached_.begin(), s.reached_.end(), 0);
    }
    /// The power delivered to the patches reached, in patch order, into `out`; then reset.
    void drain_reached(double unit, SparsePower &out) {
        constexpr std::size_t words_per_block = 64;
        const std::size_t blocks = (words_ + words_per_block - 1) / words_per_block;
        std::vector<std::uint64_t> reached(words_, 0);
        std::vector<std::size_t> start(blocks + 1, 0);  // each block's first place in out
        tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
            for (std::size_t w = b * words_per_block, end = std::min(words_, w + words_per_block); w < end; ++w) {
                for (Scores &s : scores_) reached[w] |= std::exchange(s.reached_[w], 0);
                start[b + 1] += std::size_t(std::popcount(reached[w]));
            }
        });
        for (std::size_t b = 0; b < blocks; ++b) start[b + 1] += start[b];
        out.patch.resize(start.back()), out.power.resize(start.back());
        tbb::parallel_for(std::size_t(0), blocks, [&](std::size_t b) {
            std::size_t at = start[b];
            for (std::size_t w = b * words_per_block, end = std::min(words_, w + words_per_block); w < end; ++w)
                for (std::uint64_t bits = reached[w]; bits; bits &= bits - 1) {
                    const std::size_t i = 64 * w + std::size_t(std::countr_zero(bits));
                    out.patch[at] = static_cast<std::uint32_t>(i), out.power[at] = drain(i, unit);
                    ++at;
                }
            CHECK_EQ(at, start[b + 1]);  // the block filled exactly its places
        });
    }
    std::uint64_t lost() const { return lost_.load(); }
    std::uint64_t cast() const { return cast_.load(); }

    /// A distributed run (ProcessGroup): every thread's scores, and the rays lost and cast since
    /// the last call, summed over the processes; afterwards this process's tally is everyone's.
    /// Returns the rays the other processes cast meanwhile. Nothing without `sharing`.
    std::uint64_t share(const ProcessGroup *sharing) {
        if (!sharing) return 0;
        std::vector<std::int64_t> acc(3 * n_, 0);
        std::vector<std::uint64_t> reached(words_, 0);
        for (Scores &s : scores_) {
            for (std::size_t k = 0; k < acc.size(); ++k) acc[k] += std::exchange(s.acc_[k], 0);
            for (std::size_t w = 0; w < words_; ++w) reached[w] |= std::exchange(s.reached_[w], 0);
        }
        std::int64_t counts[2] = {std::int64_t(lost_.load() - shared_lost_), std::int64_t(cast_.load() - shared_cast_)};
        const std::int64_t cast_here = counts[1];
        sharing->sum(acc);
        sharing->bitwise_or(reached);
        sharing->sum(counts);
        Scores &mine = local();
        mine.acc_ = std::move(acc), mine.reached_ = std::move(reached);
        lost_ = shared_lost_ += std::uint64_t(counts[0]);
        cast_ = shared_cast_ += std::uint64_t(counts[1]);
        return std::uint64_t(counts[1] - cast_here);
    }

  private:
    /// Patch i's sum over the threads' scores, as power; and reset them.
    Eigen::RowVector3d drain(std::size_t i, double unit) {
        std::array<std::int64_t, 3> sum{};
        for (Scores &s : scores_)
            for (std::size_t c = 0; c < 3; ++c) sum[c] += std::exchange(s.acc_[3 * i + c], 0);
        return {double(sum[0]) * unit / kFixedOne, double(sum[1]) * unit / kFixedOne, double(sum[2]) * unit / kFixedOne};
    }
    std::size_t n_, words_;
    tbb::enumerable_thread_specific<Scores> scores_;
    std::atomic<std::uint64_t> lost_{0}, cast_{0};
    std::uint64_t shared_lost_ = 0, shared_cast_ = 0;  // the counts over every process at the last share()
};

/// body(first, end) for this process's blocks of kBlock of [0, count), in parallel: every block,
/// or with `sharing` every processes()-th from index(). Each ray or particle is seeded by its own
/// index, so which process or thread takes a block changes nothing.
template <class Body>
void for_my_blocks(std::uint64_t count, const ProcessGroup *sharing, const Body &body) {
    const std::uint64_t blocks = (count + kBlock - 1) / kBlock, stride = sharing ? sharing->processes() : 1,
                        first = sharing ? sharing->index() : 0;
    const std::uint64_t mine = blocks > first ? (blocks - first + stride - 1) / stride : 0;
    tbb::parallel_for(std::uint64_t(0), mine, [&](std::uint64_t t) {
        const std::uint64_t b = first + t * stride;
        body(b * kBlock, std::min(count, (b + 1) * kBlock));
    });
}

/// A share in fixed point, rounded half away from zero (inline: std::llround is a call).
std::array<std::int64_t, 3> fixed_share(const Eigen::RowVector3d &ratio) {
    auto fixed = [](double x) {
        x *= kFixedOne;
        return static_cast<std::int64_t>(x >= 0 ? x + 0.5 : x - 0.5);
    };
    return {fixed(ratio(0)), fixed(ratio(1)), fixed(ratio(2))};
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

    /// One pass: rays leave the sources in proportion to |power| (summed over channels), each
    /// carrying its source's power / its expected number of rays, and the tally gets what they
    /// deliver; returns the worth of a unit share, for draining the tally (0: nothing was shot).
    /// Sources: size(), patch(m) and power(m) of source m (patches in increasing order). Batch
    /// and iteration name the pass's streams, and each patch's stream is named by the patch.
    template <class Sources>
    double shoot(const Sources &sources, std::uint64_t rays, std::uint64_t batch, std::uint64_t iteration, Progress &progress) {
        rays = std::clamp<std::uint64_t>(rays, 1, kMaxRaysPerShot);
        weight_.resize(sources.size());
        parallel_over(sources.size(), [&](std::size_t m) { weight_[m] = scalar(sources.power(m)); });
        Rng offset(o_.seed, hash(kOffset, batch, iteration));
        alloc_.build(weight_, rays, offset.uniform());
        const Allocation &alloc = alloc_;
        if (!(alloc.total > 0)) return 0;
        const double epsilon = vis_.epsilon();
        for_my_blocks(rays, o_.sharing, [&](std::uint64_t first, std::uint64_t end_of_block) {
            check_interrupt();  // Ctrl-C: Interrupted leaves the parallel loop, nothing is written
            thread_local std::vector<Ray> batch_rays;
            thread_local std::vector<Hit> hits;
            struct Run {
                std::size_t end;  // in batch_rays
                std::array<std::int64_t, 3> share;
            };
            thread_local std::vector<Run> runs;
            batch_rays.clear(), runs.clear();
            // The block's rays, a run of them per source (in order).
            std::uint32_t m = alloc.source_of(first);
            for (std::uint64_t k = first; k < end_of_block;) {
                m = alloc.source_of(k, m);
                const std::uint32_t i = sources.patch(m);
                const std::uint64_t stream = hash(kShoot, batch, iteration, i), end = std::min(end_of_block, alloc.first[m + 1]);
                const PatchRays patch(mesh_, i, alloc.first[m + 1] - alloc.first[m], mix64(stream), epsilon);
                Rng rng(o_.seed, stream);
                if (k > alloc.first[m]) rng.advance(4 * (k - alloc.first[m]));
                for (; k < end; ++k) batch_rays.push_back(patch(k - alloc.first[m], rng));
                runs.push_back({batch_rays.size(), fixed_share(sources.power(m) / weight_[m])});
            }
            hits.resize(batch_rays.size());
            vis_.closest_hits(batch_rays, hits);
            Tally::Scores &score = tally_.local();
            std::uint64_t lost = 0;
            std::size_t r = 0;
            for (const Run &run : runs)
                for (; r < run.end; ++r) {
                    const std::uint32_t j = hits[r].patch;
                    if (j < n_ && glm::dot(batch_rays[r].direction, mesh_.patches[j].normal) < 0) score.add(j, run.share);
                    else ++lost;
                }
            tally_.lose(lost), tally_.cast(hits.size());
            progress.advance(hits.size());
        });
        progress.advance(tally_.share(o_.sharing));
        return alloc.total / double(rays);
    }

    struct Batch {
        Radiosity B, H;  // per patch
    };

    /// One batch of stochastic Jacobi.
    Batch jacobi_batch(std::uint64_t batch, std::uint64_t budget, Progress &progress) {
        // Incremental: shoot the unshot power, rays in proportion to it, until 10⁻⁶ is left. It
        // lives where the last pass's rays arrived (SparsePower): a pass costs O(its rays).
        Radiosity P = emitted_;
        SparsePower unshot;
        for (std::uint32_t i = 0; i < n_; ++i)
            if (scalar(emitted_.row(i)) > 0) unshot.patch.push_back(i), unshot.power.push_back(emitted_.row(i));
        auto power_of = [](const SparsePower &u) { return sum_over(u.size(), [&](std::size_t m) { return scalar(u.power[m]); }); };
        const double S0 = power_of(unshot);
        const double base = std::max(1.0, o_.incremental_share * double(budget) * (1 - mean_rho_));  // rays for the emitted power
        const std::uint64_t cast_before = tally_.cast();
        int k = 0;
        double S = S0;
        const struct {
            const SparsePower &u;
            std::size_t size() const { return u.size(); }
            std::uint32_t patch(std::size_t m) const { return u.patch[m]; }
            const Eigen::RowVector3d &power(std::size_t m) const { return u.power[m]; }
        } unshot_sources{unshot};
        for (; k < kMaxIncremental && S > kUnshotStop * S0; ++k) {
            const auto rays = static_cast<std::uint64_t>(std::max(64.0, std::round(base * S / S0)));
            const double unit = shoot(unshot_sources, rays, batch, std::uint64_t(k), progress);
            tally_.drain_reached(unit, unshot);
            parallel_over(unshot.size(), [&](std::size_t m) {
                const auto i = Eigen::Index(unshot.patch[m]);
                unshot.power[m] = unshot.power[m].cwiseProduct(rho_.row(i));
                P.row(i) += unshot.power[m];
            });
            S = power_of(unshot);
        }
        if (batch == 0) {
            incremental_iterations_ = k;
            const std::uint64_t cast = tally_.cast() - cast_before;
            closed_ = closed(tally_.lost(), cast);
            use_cv_ = o_.control_variate && closed_;
        }
        if (S > 1e-3 * S0) truncated_ = true;
        // Regular: P ← Φ_E + ρ × shoot(P̄), P̄ the running average of the regular iterations;
        // what is shot is P̄ − cA, c the control variate, and cA is added back to what arrives.
        // Iteration r's P̄ is E + ρ ⊙ R/(r − 1), R the sum of what the iterations before it
        // received (for r = 1, P from the incremental phase): one n × 3 array read and written
        // per pass, as the passes are bound by memory traffic at 10⁵ patches and more.
        const std::uint64_t used = tally_.cast() - cast_before;
        const std::uint64_t rest = std::max(budget > used ? budget - used : 0, budget / 4);
        const int K = std::max(1, o_.regular_iterations);
        const auto rays = std::max<std::uint64_t>(1, rest / std::uint64_t(K));
        Eigen::RowVector3d c = Eigen::RowVector3d::Zero();
        if (use_cv_) c = median_radiosity(P);
        if (batch == 0) control_variate_ = RGB(c(0), c(1), c(2));
        Radiosity R = Radiosity::Zero(n_, 3);
        int done = 0;  // iterations in R
        struct {
            const Solver &s;
            const Radiosity &P, &R;
            const Eigen::RowVector3d &c;
            const int &done;
            std::size_t size() const { return s.n_; }
            std::uint32_t patch(std::size_t m) const { return static_cast<std::uint32_t>(m); }
            Eigen::RowVector3d power(std::size_t m) const {
                const auto i = Eigen::Index(m);
                const Eigen::RowVector3d average = done == 0 ? Eigen::RowVector3d(P.row(i))
                                                             : Eigen::RowVector3d(s.emitted_.row(i) + s.rho_.row(i).cwiseProduct(R.row(i)) / double(done));
                return average - s.area_(i) * c;
            }
        } average_sources{*this, P, R, c, done};
        for (; done < K; ++done) {
            const double unit = shoot(average_sources, rays, batch, std::uint64_t(kMaxIncremental + done + 1), progress);
            tally_.drain_all(unit, [&](std::size_t u, const Eigen::RowVector3d &arrived) {
                const auto i = Eigen::Index(u);
                R.row(i) += arrived + area_(i) * c;
            });
        }
        Batch out{Radiosity(n_, 3), Radiosity(n_, 3)};
        parallel_over(n_, [&](std::size_t u) {
            const auto i = Eigen::Index(u);
            out.H.row(i) = R.row(i) / (double(K) * area_(i));
            out.B.row(i) = (emitted_.row(i) / area_(i)) + rho_.row(i).cwiseProduct(out.H.row(i));
        });
        return out;
    }

    /// One batch of the random walk.
    Batch walk_batch(std::uint64_t batch, std::uint64_t budget, Progress &progress) {
        const auto particles = std::clamp<std::uint64_t>(static_cast<std::uint64_t>(double(budget) * (1 - mean_rho_)), 1, kMaxRaysPerShot);
        weight_.resize(n_);
        parallel_over(n_, [&](std::size_t i) { weight_[i] = scalar(emitted_.row(Eigen::Index(i))); });
        Rng offset(o_.seed, hash(kOffset, batch, kWalk));
        alloc_.build(weight_, particles, offset.uniform());
        const Allocation &alloc = alloc_;
        const double epsilon = vis_.epsilon();
        for_my_blocks(particles, o_.sharing, [&](std::uint64_t first, std::uint64_t end_of_block) {
            check_interrupt();
            Tally::Scores &score = tally_.local();
            struct Particle {
                Rng rng;
                Eigen::RowVector3d w;
            };
            std::vector<Particle> alive;
            std::vector<Ray> rays;
            std::vector<Hit> hits;
            // The block's particles, a run of them per emitter (set up once per run, as in shoot).
            std::uint32_t i = alloc.source_of(first);
            for (std::uint64_t k = first; k < end_of_block;) {
                i = alloc.source_of(k, i);
                const PatchRays patch(mesh_, i, alloc.first[i + 1] - alloc.first[i], mix64(hash(kWalk, batch, i, ~0ull)), epsilon);
                const Eigen::RowVector3d w = emitted_.row(i) / weight_[i];
                for (const std::uint64_t end = std::min(end_of_block, alloc.first[i + 1]); k < end; ++k) {
                    Rng rng(o_.seed, hash(kWalk, batch, k));
                    rays.push_back(patch(k - alloc.first[i], rng));
                    alive.push_back({rng, w});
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
                    score.add(j, fixed_share(q.w));  // the collision estimator scores what arrives
                    const double survive = rho_.row(j).maxCoeff();
                    if (!(q.rng.uniform() < survive)) continue;  // absorbed
                    q.w = q.w.cwiseProduct(rho_.row(j)) / survive;
                    // The walk of the discrete system (constant radiosity over each patch, as the
                    // matrix and stochastic Jacobi have it): the particle leaves j from a uniform
                    // point of j, not from where it arrived (that would be the continuous
                    // solution's walk, the path tracer's).
                    const Point2 u{q.rng.uniform(), q.rng.uniform()}, v{q.rng.uniform(), q.rng.uniform()};
                    const auto polygon = mesh_.corners(j, corners);
                    const Point3 x = PatchRays::point(polygon, PatchRays::kind_of(polygon), v);
                    const Vector3 d = Frame::from_normal(p->normal).to_world(warp::square_to_cosine_hemisphere(u));
                    rays[kept] = Ray{x + epsilon * p->normal, d, j, true};  // d of unit length, lifted
                    alive[kept] = q;
                    ++kept;
                }
                rays.resize(kept);
                alive.erase(alive.begin() + static_cast<std::ptrdiff_t>(kept), alive.end());
            }
            if (!rays.empty()) truncated_ = true;
            tally_.lose(lost), tally_.cast(cast);
            progress.advance(cast);
        });
        progress.advance(tally_.share(o_.sharing));
        if (o_.sharing) {
            std::int64_t truncated = truncated_;
            o_.sharing->sum(std::span(&truncated, 1));
            truncated_ = truncated > 0;
        }
        if (batch == 0) closed_ = closed(tally_.lost(), tally_.cast());
        Batch out{Radiosity(n_, 3), Radiosity(n_, 3)};
        tally_.drain_all(alloc.total / double(particles), [&](std::size_t u, const Eigen::RowVector3d &received) {
            const auto i = Eigen::Index(u);
            out.B.row(i) = (emitted_.row(i) + rho_.row(i).cwiseProduct(received)) / area_(i);
            out.H.row(i) = received / area_(i);
        });
        return out;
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
    /// The area-weighted median of B = P / A, per channel: the least B at which the area of the
    /// patches at or below it reaches half the total. By selection (nth_element), O(n).
    Eigen::RowVector3d median_radiosity(const Radiosity &P) const {
        Eigen::RowVector3d c;
        std::vector<std::pair<double, double>> v(n_);  // (B, area)
        for (int ch = 0; ch < 3; ++ch) {
            for (std::uint32_t i = 0; i < n_; ++i) v[i] = {P(i, ch) / area_(i), area_(i)};
            double target = 0.5 * area_.sum();
            std::size_t lo = 0, hi = v.size();
            while (hi - lo > 1) {
                const std::size_t mid = lo + (hi - lo) / 2;
                std::nth_element(v.begin() + std::ptrdiff_t(lo), v.begin() + std::ptrdiff_t(mid), v.begin() + std::ptrdiff_t(hi));
                double left = 0;
                for (std::size_t k = lo; k < mid; ++k) left += v[k].second;
                if (left >= target) hi = mid;
                else target -= left, lo = mid;
            }
            c(ch) = v[lo].first;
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
    std::vector<double> weight_;  // shoot()'s, kept from pass to pass
    Allocation alloc_;
    int incremental_iterations_ = 0;
    bool closed_ = false, use_cv_ = false;
    std::atomic<bool> truncated_{false};
    RGB control_variate_{0.0};
};

}  // namespace

std::string stochastic_shortfall(const std::string &method, double rho_max) {
    if (!(rho_max > 0 && rho_max < 1)) return "";
    // Both leave ρ_max^k of the power after k iterations or bounces: k = ln(10⁻⁶) / ln ρ_max
    // reaches the stopping share.
    const double needed = std::log(kUnshotStop) / std::log(rho_max);
    const bool walk = method == "random-walk";
    const int limit = walk ? kMaxBounces : kMaxIncremental;
    if (needed <= limit) return "";
    char text[160];
    std::snprintf(text, sizeof text, "about %.3g %s, more than its %d", needed, walk ? "bounces per particle" : "incremental iterations", limit);
    return text;
}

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
