// Hierarchical radiosity with clustering: refinement passes, Jacobi sweeps with push–pull, and
// the solution on the leaves (hierarchical.h).
#include "radiosity/hierarchical.h"

#include "core/check.h"
#include "core/error.h"
#include "core/frame.h"
#include "core/hash.h"
#include "core/interrupt.h"
#include "core/memory.h"
#include "core/progress.h"
#include "core/rng.h"
#include "core/sampling.h"
#include "radiosity/links.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_invoke.h>

#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <memory>
#include <unordered_map>

namespace lambert::radiosity {

double min_element_area(const PatchMesh &mesh, const HierarchicalOptions &options) {
    if (options.min_area > 0) return options.min_area;
    double area = 0;
    for (std::uint32_t p = 0; p < mesh.radiating_patches; ++p) area += mesh.patches[p].area;
    return 1e-4 * area;
}

namespace {
using namespace hr;
using Clock = std::chrono::steady_clock;

Vector3 to_vector(const std::array<float, 3> &d) { return {d[0], d[1], d[2]}; }

/// Which nodes this process refines and gathers, in a run on several processes (a ProcessGroup).
/// Each owns a contiguous run of the input patches in cluster order, of about equal length, and
/// their elements; a cluster whose patches all lie in one run is that process's. The clusters
/// that straddle two runs (at most K − 1 paths from the root; for 2 processes the root alone)
/// are shared: every process refines and gathers them alike, from the same state, so that what
/// they hand to each process's nodes is what one process alone would hand them.
class Partition {
  public:
    static constexpr std::uint32_t kShared = 0xFFFFFFFFu;
    Partition(const Hierarchy &h, const ProcessGroup *group)
        : group_(group && group->processes() > 1 ? group : nullptr), me_(group_ ? group_->index() : 0) {
        const std::uint32_t n = h.patch_count(), K = group_ ? group_->processes() : 1;
        patch_owner_.assign(n, 0);
        patches_of_.resize(K);
        for (std::uint32_t k = 0; k < n; ++k) patch_owner_[h.order[k]] = static_cast<std::uint32_t>(std::uint64_t(k) * K / n);
        for (std::uint32_t p = 0; p < n; ++p) patches_of_[patch_owner_[p]].push_back(p);
        cluster_owner_.resize(h.clusters.size());
        for (std::size_t c = 0; c < h.clusters.size(); ++c) {
            const Cluster &cl = h.clusters[c];
            const std::uint32_t first = patch_owner_[h.order[cl.begin]], last = patch_owner_[h.order[cl.end - 1]];
            cluster_owner_[c] = first == last ? first : kShared;  // owners grow along `order`
        }
    }
    bool distributed() const { return group_ != nullptr; }
    /// The group's collectives (distributed() only), timed: the seconds spent in them include
    /// the wait for the slowest process.
    std::vector<std::uint64_t> concatenate(std::span<const std::uint64_t> mine) const {
        const auto t = Clock::now();
        std::vector<std::uint64_t> all = group_->concatenate(mine);
        seconds_ += std::chrono::duration<double>(Clock::now() - t).count();
        bytes_ += 8.0 * double(all.size() - mine.size());
        return all;
    }
    void sum(std::span<std::int64_t> values) const {
        const auto t = Clock::now();
        group_->sum(values);
        seconds_ += std::chrono::duration<double>(Clock::now() - t).count();
    }
    double seconds() const { return seconds_; }
    double bytes_received() const { return bytes_; }
    std::uint32_t me() const { return me_; }
    std::uint32_t processes() const { return static_cast<std::uint32_t>(patches_of_.size()); }
    bool owns_patch(std::uint32_t p) const { return patch_owner_[p] == me_; }
    /// Each process's input patches, ascending.
    const std::vector<std::uint32_t> &patches_of(std::uint32_t process) const { return patches_of_[process]; }
    /// Whether this process refines and gathers node n: its own, or a shared cluster.
    bool visits(const Hierarchy &h, NodeRef n) const {
        if (!n.is_cluster()) return owns_patch(h.elements[n.index()].patch);
        const std::uint32_t owner = cluster_owner_[n.index()];
        return owner == me_ || owner == kShared;
    }
    /// Whether this process counts n's links in the totals: its own; a shared one on process 0.
    bool counts(const Hierarchy &h, NodeRef n) const {
        if (!n.is_cluster()) return owns_patch(h.elements[n.index()].patch);
        const std::uint32_t owner = cluster_owner_[n.index()];
        return owner == me_ || (owner == kShared && me_ == 0);
    }

  private:
    const ProcessGroup *group_;
    std::uint32_t me_;
    mutable double seconds_ = 0, bytes_ = 0;
    std::vector<std::uint32_t> patch_owner_, cluster_owner_;
    std::vector<std::vector<std::uint32_t>> patches_of_;
};

/// Element k's subtree in preorder: f(index) for it and every descendant.
template <class F>
void for_subtree(const Hierarchy &h, std::uint32_t k, const F &f) {
    f(k);
    const std::uint32_t first = h.elements[k].first_child.load(std::memory_order_acquire);
    if (first != kNone)
        for (std::uint32_t c = 0; c < 4; ++c) for_subtree(h, first + c, f);
}

std::uint64_t bits_of(double x) { return std::bit_cast<std::uint64_t>(x); }
double double_of(std::uint64_t b) { return std::bit_cast<double>(b); }

/// Sums counts over the processes (nothing on one).
void sum_over(const Partition &part, std::span<std::int64_t> values) {
    if (part.distributed()) part.sum(values);
}

/// After a refinement pass on several processes, each has split the elements its own links
/// asked for (its receivers, and sources anywhere): every process makes every split that any
/// made, so that all hold one process's tree (the same elements; storage indices may differ).
/// The elements from `before` on are the pass's, made four at a time; a split travels as its
/// element's input patch, depth and path of child indices (2 bits a level).
void share_splits(Hierarchy &h, const Partition &part, std::size_t before) {
    if (!part.distributed()) return;
    constexpr std::uint64_t kMaxDepth = 32;  // 2 bits a level in 64
    std::vector<std::uint64_t> mine;
    for (std::size_t k = before; k < h.elements.size(); k += 4) {
        const std::uint32_t split = h.elements[k].parent;
        const Element &e = h.elements[split];
        std::uint64_t path = 0;
        if (e.depth <= kMaxDepth)
            for (std::uint32_t x = split; h.elements[x].depth > 0; x = h.elements[x].parent) {
                const std::uint32_t parent = h.elements[x].parent;
                path |= std::uint64_t(x - h.elements[parent].first_child.load()) << (2 * (h.elements[x].depth - 1));
            }
        mine.push_back(std::uint64_t(e.patch) << 8 | e.depth);
        mine.push_back(path);
    }
    const std::vector<std::uint64_t> all = part.concatenate(mine);
    // Every process sees a split too deep to record, and stops with the same message.
    for (std::size_t k = 0; k + 1 < all.size(); k += 2)
        if ((all[k] & 0xFF) > kMaxDepth)
            throw ResourceError("hierarchical radiosity: an element " + std::to_string(all[k] & 0xFF) +
                                " levels below its input patch was split, deeper than a run on several processes records (" +
                                std::to_string(kMaxDepth) + "); raise --min-area");
    for (std::size_t k = 0; k + 1 < all.size(); k += 2) {
        std::uint32_t x = static_cast<std::uint32_t>(all[k] >> 8);
        const int depth = static_cast<int>(all[k] & 0xFF);
        for (int level = 0; level <= depth; ++level) {
            const std::uint32_t first = h.children(x);
            CHECK_NE(first, kNone);  // the same geometry splits alike on every process
            if (level < depth) x = first + static_cast<std::uint32_t>((all[k + 1] >> (2 * level)) & 3);
        }
    }
}

/// One refinement pass: every node's links, checked against the oracle with B as it is, split
/// where too coarse; a node's links are handled by one task, in their order, and its children
/// (handed the links split at the receiver's side) are handled after it, in parallel.
class Refiner {
  public:
    Refiner(Hierarchy &h, LinkBuilder &builder, double threshold, const Partition &part)
        : h_(h), builder_(builder), threshold_(threshold), part_(part) {}

    void run() { node(h_.root); }
    std::atomic<std::size_t> refined{0}, blocked{0};

  private:
    std::vector<Link> &links_of(NodeRef n) { return n.is_cluster() ? h_.clusters[n.index()].links : h_.elements[n.index()].links; }

    /// The children of n, split now where n is an element not split before (n can be split).
    std::array<NodeRef, 4> children(NodeRef n, int &count) {
        std::array<NodeRef, 4> out{};
        if (n.is_cluster()) {
            const Cluster &c = h_.clusters[n.index()];
            out[0] = c.children[0], out[1] = c.children[1];
            count = 2;
            return out;
        }
        const std::uint32_t first = h_.children(n.index());
        count = first == kNone ? 0 : 4;
        for (int k = 0; k < count; ++k) out[k] = NodeRef::element(first + static_cast<std::uint32_t>(k));
        return out;
    }

    static Link candidate(NodeRef source) {
        Link l;
        l.source = source;
        l.pending = true;
        return l;
    }

    void node(NodeRef R) {
        check_interrupt();
        if (!part_.visits(h_, R)) {  // another process's: what a shared cluster handed it is refined there
            std::vector<Link>().swap(links_of(R));
            return;
        }
        const bool counted = part_.counts(h_, R);
        std::vector<Link> work = std::move(links_of(R));
        links_of(R).clear();
        std::vector<Link> kept;
        kept.reserve(work.size());
        for (std::size_t w = 0; w < work.size(); ++w) {
            const Link l = work[w];
            int count = 0;
            if (l.source == R) {  // a cluster's link to itself: every pair of its children
                const auto kids = children(R, count);
                for (int a = 0; a < count; ++a)
                    for (int b = 0; b < count; ++b)
                        if (a != b || kids[a].is_cluster()) links_of(kids[a]).push_back(candidate(kids[b]));
                continue;
            }
            LinkBuilder::Decision d;
            if (!l.pending) {
                if (builder_.error(R, l) <= threshold_ || (d = builder_.split_choice(R, l.source)) == LinkBuilder::Decision::accept) {
                    kept.push_back(l);
                    continue;
                }
                if (counted) refined.fetch_add(1, std::memory_order_relaxed);
            } else {
                const LinkBuilder::Outcome out = builder_.evaluate(R, l.source, threshold_);
                d = out.decision;
                if (d == LinkBuilder::Decision::accept) {
                    if (out.blocked && counted) blocked.fetch_add(1, std::memory_order_relaxed);
                    kept.push_back(out.link);
                    continue;
                }
                if (d == LinkBuilder::Decision::cull) continue;
            }
            if (d == LinkBuilder::Decision::split_receiver) {
                const auto kids = children(R, count);
                for (int k = 0; k < count; ++k) links_of(kids[k]).push_back(candidate(l.source));
            } else {
                const auto kids = children(l.source, count);
                for (int k = 0; k < count; ++k) work.push_back(candidate(kids[k]));
            }
        }
        kept.shrink_to_fit();
        links_of(R) = std::move(kept);
        // The children: a cluster's two, an element's four where it has been split.
        if (R.is_cluster()) {
            const Cluster &c = h_.clusters[R.index()];
            tbb::parallel_invoke([&] { node(c.children[0]); }, [&] { node(c.children[1]); });
        } else if (h_.elements[R.index()].has_children()) {
            const std::uint32_t first = h_.elements[R.index()].first_child.load(std::memory_order_acquire);
            tbb::parallel_for(0u, 4u, [&](std::uint32_t k) { node(NodeRef::element(first + k)); });
        }
    }

    Hierarchy &h_;
    LinkBuilder &builder_;
    double threshold_;
    const Partition &part_;
};

/// Jacobi sweeps with push–pull over the hierarchy's links.
class Sweeper {
  public:
    Sweeper(Hierarchy &h, const Partition &part) : h_(h), part_(part) {}

    /// One sweep: gathers through every link from the exitance as it is, pushes the irradiance
    /// down to the leaves and sets B = E + ρ · scale · H there (scale: the closure's, per
    /// element index, or 1), pulls the area averages up. Returns Σ A |ΔB|² over the leaves.
    /// With `unit`, every source's exitance counts as 1 and nothing is updated: the leaves' H
    /// (row_sums) is then Σ of the factors each gathers through.
    double sweep(bool unit, const std::vector<double> *scale = nullptr) {
        unit_ = unit;
        scale_ = scale;
        const std::size_t n_elements = h_.elements.size();
        leaf_H_.resize(n_elements);
        // 1. Gather at every node through its own links.
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, h_.clusters.size(), 64), [&](const auto &range) {
            for (std::size_t k = range.begin(); k < range.end(); ++k) gather_cluster(h_.clusters[k]);
        });
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_elements, 256), [&](const auto &range) {
            for (std::size_t k = range.begin(); k < range.end(); ++k) gather_element(h_.elements[k]);
        });
        // 2. What the clusters gathered, handed down to their patches, and push–pull per input patch.
        const std::uint32_t n = h_.patch_count();
        change_.assign(n, 0.0);
        std::vector<RGB> newB(unit ? 0 : n_elements);
        newB_ = &newB;
        if (h_.root.is_cluster()) hand_down(h_.root.index(), Received{});
        else if (n == 1 && part_.owns_patch(0)) change_[0] = push(0, RGB(0.0));
        if (!unit) share(newB);
        double change = 0;
        for (double c : change_) change += c;  // in patch order: the same sum for any thread count
        if (!unit) {
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n_elements, 1024), [&](const auto &range) {
                for (std::size_t k = range.begin(); k < range.end(); ++k) h_.elements[k].B = newB[k];
            });
            h_.update_cluster_power();
        }
        return change;
    }

    /// Irradiance gathered at leaf element k in the last sweep.
    const RGB &leaf_H(std::uint32_t k) const { return leaf_H_[k]; }

  private:
    RGB source_B(NodeRef s) const { return unit_ ? RGB(1.0) : h_.elements[s.index()].B; }
    RGB source_intensity(NodeRef s, const Vector3 &d) const { return h_.intensity(s, d, unit_); }

    void gather_cluster(Cluster &c) {
        c.flux.resize(c.links.size());
        for (std::size_t k = 0; k < c.links.size(); ++k) {
            const Link &l = c.links[k];
            if (l.factor == 0) {  // hidden: kept for the refinement, carries nothing
                c.flux[k] = RGB(0.0);
                continue;
            }
            const Vector3 d = to_vector(l.direction);
            c.flux[k] = double(l.factor) * (l.kind == LinkKind::cluster_element ? source_B(l.source) : source_intensity(l.source, -d));
        }
    }

    void gather_element(Element &e) {
        RGB H(0.0);
        for (const Link &l : e.links) {
            if (l.factor == 0) continue;  // hidden
            if (l.kind == LinkKind::element_element) H += double(l.factor) * source_B(l.source);
            else H += double(l.factor) * source_intensity(l.source, -to_vector(l.direction));
        }
        e.H = H;
    }

    /// Light arriving at a cluster along a direction d (toward its source), Φ per unit cosine.
    struct Incoming {
        Vector3 d;
        RGB flux;
    };
    /// What a cluster's patches get from it and its ancestors: per channel U = Σ Φ d over the
    /// links whose d all of the cluster's normals face (a patch of normal n gets n · U), and the
    /// links whose plane cuts its normal cone, for its children to sort out.
    struct Received {
        std::array<Vector3, 3> U{};
        std::vector<Incoming> pending;
    };

    /// Hands cluster `index`'s gathered light and `in` down to its patches, then pushes each
    /// patch's irradiance into its elements (push). Exact: a patch gets Σ Φ cos⁺(n, d) over the
    /// links of all its clusters, each link opened only as far down as its plane cuts the cones.
    void hand_down(std::uint32_t index, Received in) {
        const Cluster &c = h_.clusters[index];
        std::vector<Incoming> pending;
        auto take = [&](const Vector3 &d, const RGB &flux) {
            switch (facing(c, d)) {
            case Facing::front:
                for (int ch = 0; ch < 3; ++ch) in.U[ch] += flux[ch] * d;
                break;
            case Facing::back: break;
            case Facing::both: pending.push_back({d, flux});
            }
        };
        for (const Incoming &i : in.pending) take(i.d, i.flux);
        for (std::size_t k = 0; k < c.links.size(); ++k)
            if (c.links[k].factor != 0) take(to_vector(c.links[k].direction), c.flux[k]);
        in.pending = std::move(pending);
        auto child = [&](NodeRef node, Received r) {
            if (!part_.visits(h_, node)) return;  // another process's patches
            if (node.is_cluster()) return hand_down(node.index(), std::move(r));
            const std::uint32_t p = node.index();
            const Normal3 &normal = h_.elements[p].normal;
            RGB down(glm::dot(normal, r.U[0]), glm::dot(normal, r.U[1]), glm::dot(normal, r.U[2]));
            for (const Incoming &i : r.pending) down += std::max(0.0, glm::dot(normal, i.d)) * i.flux;
            change_[p] = push(p, h_.exposure[p] * down);  // none of it inside a solid
        };
        if (c.end - c.begin > 256) {
            Received copy = in;
            tbb::parallel_invoke([&] { child(c.children[0], std::move(copy)); }, [&] { child(c.children[1], std::move(in)); });
        } else {
            child(c.children[0], in);
            child(c.children[1], std::move(in));
        }
    }

    /// Push `down` into element k's subtree, set its leaves' new B, return Σ A |ΔB|² of its leaves.
    /// The new B and the pulled averages go to newB_ (the sweep reads the old ones until it ends).
    double push(std::uint32_t k, RGB down) {
        const Element &e = h_.elements[k];
        down += e.H;
        if (!e.has_children()) {
            leaf_H_[k] = down;
            if (unit_) return 0;
            const double s = scale_ ? (*scale_)[k] : 1.0;
            const RGB B = h_.E[e.patch] + h_.rho[e.patch] * (s * down);
            (*newB_)[k] = B;
            const RGB d = B - e.B;
            return e.area * glm::dot(d, d);
        }
        const std::uint32_t first = e.first_child.load(std::memory_order_acquire);
        double change = 0;
        RGB pulled(0.0);
        for (std::uint32_t c = 0; c < 4; ++c) {
            change += push(first + c, down);
            if (!unit_) pulled += h_.elements[first + c].area * (*newB_)[first + c];
        }
        if (!unit_) (*newB_)[k] = pulled / e.area;
        return change;
    }

    /// On several processes: each has the new B of its own patches' elements and their change;
    /// every process gets all of them (each process's patches ascending, each subtree in preorder).
    void share(std::vector<RGB> &newB) {
        if (!part_.distributed()) return;
        std::vector<std::uint64_t> mine;
        for (const std::uint32_t p : part_.patches_of(part_.me())) {
            mine.push_back(bits_of(change_[p]));
            for_subtree(h_, p, [&](std::uint32_t k) {
                for (int c = 0; c < 3; ++c) mine.push_back(bits_of(newB[k][c]));
            });
        }
        const std::vector<std::uint64_t> all = part_.concatenate(mine);
        std::size_t at = 0;
        for (std::uint32_t r = 0; r < part_.processes(); ++r)
            for (const std::uint32_t p : part_.patches_of(r)) {
                change_[p] = double_of(all[at++]);
                for_subtree(h_, p, [&](std::uint32_t k) {
                    for (int c = 0; c < 3; ++c) newB[k][c] = double_of(all[at++]);
                });
            }
        CHECK_EQ(at, all.size());
    }

    Hierarchy &h_;
    const Partition &part_;
    bool unit_ = false;
    const std::vector<double> *scale_ = nullptr;
    std::vector<RGB> leaf_H_;
    std::vector<double> change_;
    std::vector<RGB> *newB_ = nullptr;
};

/// Leaves of element k's subtree, in tree order.
void collect_leaves(const Hierarchy &h, std::uint32_t k, std::vector<std::uint32_t> &out) {
    const Element &e = h.elements[k];
    if (!e.has_children()) {
        out.push_back(k);
        return;
    }
    const std::uint32_t first = e.first_child.load(std::memory_order_acquire);
    for (std::uint32_t c = 0; c < 4; ++c) collect_leaves(h, first + c, out);
}

/// What 16 probe rays from every input patch (4 stratified points, 4 stratified cosine-distributed
/// directions from each) say about the scene.
struct Probe {
    // Per input patch, the share of it not inside a solid: of its 4 points, those whose 4 rays do
    // not all hit the back of a patch. A cluster's patches get what it gathered by their own
    // cosines but not by their own visibility; a floor patch under a block (inside it, as the
    // path tracer sees it: every ray meets the block's inner faces) would get the light of the
    // cluster around it, which its exposure 0 keeps out.
    std::vector<double> exposure;
    // Closed as the radiating patches see it: every ray hit the front of a radiating patch. Then
    // every leaf's true row sum is 1.
    bool closed = true;
};

Probe probe(const Hierarchy &h, const lambert::Visibility &visibility, std::uint64_t seed) {
    const std::uint32_t n = h.patch_count();
    const std::size_t all = h.mesh.patches.size();
    Probe out;
    out.exposure.assign(n, 1.0);
    std::atomic<bool> open{false};
    tbb::parallel_for(tbb::blocked_range<std::uint32_t>(0, n, 64), [&](const auto &range) {
        std::vector<Ray> rays(16);
        std::vector<Hit> hits(16);
        for (std::uint32_t p = range.begin(); p < range.end(); ++p) {
            const Element &e = h.elements[p];
            Rng rng(seed, hash(0xE4905u, p));
            const Frame frame = Frame::from_normal(e.normal);
            for (int point = 0; point < 4; ++point) {
                const Hierarchy::SurfacePoint x = h.sample(NodeRef::element(p), (point % 2 + rng.uniform()) / 2, (point / 2 + rng.uniform()) / 2, 0);
                for (int k = 0; k < 4; ++k) {
                    const Vector3 d = frame.to_world(warp::square_to_cosine_hemisphere({(k % 2 + rng.uniform()) / 2, (k / 2 + rng.uniform()) / 2}));
                    rays[point * 4 + k] = {x.p + visibility.epsilon() * e.normal, d, p};
                }
            }
            visibility.closest_hits(rays, hits);
            int inside = 0;
            for (int point = 0; point < 4; ++point) {
                bool all_back = true;
                for (int k = 0; k < 4; ++k) {
                    const std::uint32_t q = hits[point * 4 + k].patch;
                    const double cosine = q < all ? glm::dot(rays[point * 4 + k].direction, h.mesh.patches[q].normal) : 0.0;
                    all_back = all_back && cosine > 0;                                      // the back of any patch
                    if (!(q < n && cosine < 0)) open.store(true, std::memory_order_relaxed);  // not a radiating patch's front
                }
                inside += all_back;
            }
            out.exposure[p] = 1 - 0.25 * inside;
        }
    });
    out.closed = !open.load();
    return out;
}

/// The leaves as a patch mesh: corners welded where their coordinates are the same bits (an
/// edge's midpoint is, from both sides), the input's obstruction-only patches after them.
PatchMesh leaf_mesh(const Hierarchy &h, const std::vector<std::uint32_t> &leaves) {
    const PatchMesh &in = h.mesh;
    PatchMesh out;
    out.surfaces = in.surfaces;
    out.max_edge = in.max_edge;
    struct Bits {
        std::size_t operator()(const Point3 &p) const {
            std::uint64_t b[3];
            std::memcpy(b, &p, sizeof b);
            return static_cast<std::size_t>(hash(b[0], b[1], b[2]));
        }
    };
    std::unordered_map<Point3, std::uint32_t, Bits> vertex_of;
    vertex_of.reserve(leaves.size() * 2);
    auto vertex = [&](const Point3 &p) {
        const auto [it, inserted] = vertex_of.emplace(p, static_cast<std::uint32_t>(out.vertices.size()));
        if (inserted) out.vertices.push_back(p);
        return it->second;
    };
    out.patches.reserve(leaves.size() + (in.patches.size() - in.radiating_patches));
    for (const std::uint32_t k : leaves) {
        const Element &e = h.elements[k];
        Patch p;
        for (int c = 0; c < 4; ++c) p.v[c] = vertex(e.corners[std::min(c, e.corner_count - 1)]);
        p.surface = in.patches[e.patch].surface;
        p.area = e.area;
        p.normal = e.normal;
        p.centroid = e.centroid;
        out.patches.push_back(p);
    }
    out.radiating_patches = static_cast<std::uint32_t>(out.patches.size());
    std::array<Point3, 4> storage;
    for (std::uint32_t q = in.radiating_patches; q < in.patches.size(); ++q) {
        Patch p = in.patches[q];
        const auto corners = in.corners(q, storage);
        for (int c = 0; c < 4; ++c) p.v[c] = vertex(corners[std::min<std::size_t>(c, corners.size() - 1)]);
        out.patches.push_back(p);
    }
    for (PatchSurface &s : out.surfaces) s.patch_count = 0, s.first_patch = 0;
    for (std::uint32_t i = static_cast<std::uint32_t>(out.patches.size()); i-- > 0;) {
        PatchSurface &s = out.surfaces[out.patches[i].surface];
        s.first_patch = i;
        ++s.patch_count;
    }
    return out;
}

/// The links by kind and by sight, over every process (each counts those of the nodes it counts).
void count_links(const Hierarchy &h, const Partition &part, HierarchicalStats &s) {
    std::array<std::int64_t, 8> n{};  // links, by kind (4), by sight (3)
    auto add = [&](NodeRef node, const std::vector<Link> &links) {
        if (!part.counts(h, node)) return;
        for (const Link &l : links) {
            ++n[0];
            ++n[1 + static_cast<int>(l.kind)];
            ++n[5 + (l.sight == Sight::full ? 0 : l.sight == Sight::partial ? 1 : 2)];
        }
    };
    for (std::size_t c = 0; c < h.clusters.size(); ++c) add(NodeRef::cluster(static_cast<std::uint32_t>(c)), h.clusters[c].links);
    for (std::size_t k = 0; k < h.elements.size(); ++k) add(NodeRef::element(static_cast<std::uint32_t>(k)), h.elements[k].links);
    sum_over(part, n);
    static_assert(static_cast<int>(LinkKind::element_element) == 0 && static_cast<int>(LinkKind::element_cluster) == 1 &&
                  static_cast<int>(LinkKind::cluster_element) == 2 && static_cast<int>(LinkKind::cluster_cluster) == 3);
    s.links = std::size_t(n[0]);
    s.element_links = std::size_t(n[1]), s.element_cluster_links = std::size_t(n[2]);
    s.cluster_element_links = std::size_t(n[3]), s.cluster_cluster_links = std::size_t(n[4]);
    s.full = std::size_t(n[5]), s.partial = std::size_t(n[6]), s.hidden = std::size_t(n[7]);
}

/// The links over every process.
std::size_t link_count(const Hierarchy &h, const Partition &part) {
    std::int64_t n = 0;
    for (std::size_t c = 0; c < h.clusters.size(); ++c)
        if (part.counts(h, NodeRef::cluster(static_cast<std::uint32_t>(c)))) n += std::int64_t(h.clusters[c].links.size());
    for (std::size_t k = 0; k < h.elements.size(); ++k)
        if (part.counts(h, NodeRef::element(static_cast<std::uint32_t>(k)))) n += std::int64_t(h.elements[k].links.size());
    sum_over(part, std::span(&n, 1));
    return std::size_t(n);
}

/// The largest of each process's `x` (x itself on one).
template <class T>
T largest_over(const Partition &part, T x) {
    if (!part.distributed()) return x;
    std::uint64_t mine = std::bit_cast<std::uint64_t>(x);
    T out = x;
    for (const std::uint64_t b : part.concatenate(std::span(&mine, 1))) out = std::max(out, std::bit_cast<T>(b));
    return out;
}
}  // namespace

HierarchicalSolution solve_hierarchical(const PatchMesh &mesh, const lambert::Visibility &visibility, const HierarchicalOptions &o) {
    const auto start = Clock::now();
    std::unique_ptr<tbb::global_control> threads;
    if (o.threads > 0) threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, o.threads);
    if (mesh.radiating_patches == 0) throw InputError("hierarchical radiosity", "the scene has no radiating patch");
    const bool say = o.progress && !quiet();
    HierarchicalSolution out;
    out.epsilon = o.epsilon;
    out.min_area = min_element_area(mesh, o);
    Hierarchy h(mesh, out.min_area);
    hr::LinkOptions lo;
    lo.element_rays = o.element_rays, lo.cluster_rays = o.cluster_rays, lo.seed = o.seed;

    // The emitted power over the radiating area sets the oracle's threshold; ‖E‖ the sweeps'.
    double power = 0, total_area = 0, norm_E2 = 0;
    for (std::uint32_t p = 0; p < h.patch_count(); ++p) {
        power += h.elements[p].area * max_component(h.E[p]);
        total_area += h.elements[p].area;
        norm_E2 += h.elements[p].area * glm::dot(h.E[p], h.E[p]);
    }
    if (!(power > 0)) throw InputError("hierarchical radiosity", "no patch emits (expected a material with E > 0)");
    const double B_ref = power / total_area, threshold = o.epsilon * B_ref, norm_E = std::sqrt(norm_E2);
    out.B_ref = B_ref;
    lo.B_ref = B_ref;
    LinkBuilder builder(h, visibility, lo);
    // On several processes every one builds the whole hierarchy and probes every patch (cheap),
    // then refines and sweeps its own nodes (Partition).
    const Partition part(h, o.sharing);
    Probe probed = probe(h, visibility, o.seed);
    h.set_exposure(std::move(probed.exposure));
    if (h.root.is_cluster()) h.clusters[0].links.push_back(Link{h.root});

    Sweeper sweeper(h, part);
    Solution &record = out.record;
    record.solver = "hierarchical";
    auto solve = [&](double tol, const std::vector<double> *scale) {
        for (int it = 0; it < o.max_iterations; ++it) {
            check_interrupt();
            const double change = std::sqrt(sweeper.sweep(false, scale)) / norm_E;
            ++record.iterations;
            record.residuals.push_back(change);
            if (change < tol) return true;
        }
        return false;
    };
    // Row sums: every source at B = 1. A leaf's true row sum is at most 1, and 1 in a closed
    // scene; the links' approximations keep neither by themselves (the furnace's first-pass
    // links sum to 0.84 … 1.34 per leaf at --max-edge 0.25), and a sum above 1/ρ makes the
    // sweeps diverge. With the
    // closure, each leaf's gathered light is scaled by 1 / its row sum where the probe rays say
    // the scene is closed, and by min(1, 1 / its row sum) elsewhere: before every solve, the
    // refinement passes' loose ones too.
    const bool closed = o.closure && probed.closed;
    std::vector<std::uint32_t> leaves;
    std::vector<double> row_sum, scale;
    auto rescale = [&] {
        leaves.clear();
        for (std::uint32_t p = 0; p < h.patch_count(); ++p) collect_leaves(h, p, leaves);
        sweeper.sweep(true);
        row_sum.assign(h.elements.size(), 1.0);
        scale.assign(h.elements.size(), 1.0);
        for (const std::uint32_t k : leaves)  // on several processes: those of its own patches
            if (part.owns_patch(h.elements[k].patch)) row_sum[k] = sweeper.leaf_H(k).x;
        if (!o.closure) return;
        for (const std::uint32_t k : leaves)
            if (row_sum[k] > 0 && (closed || row_sum[k] > 1)) scale[k] = 1.0 / row_sum[k];
    };

    // Refine with B as it is, solve loosely, refine again with the new B, until a pass refines
    // no link (or the pass limit); then solve to the tolerance.
    const double loose = std::max(o.tol, 1e-3);
    bool stalled = false;
    for (int pass = 1; pass <= o.max_passes; ++pass) {
        const auto t = Clock::now();
        Refiner refiner(h, builder, threshold, part);
        const std::size_t elements_before = h.elements.size();
        refiner.run();
        share_splits(h, part, elements_before);
        const std::size_t links = link_count(h, part);
        std::array<std::int64_t, 2> counted = {std::int64_t(refiner.refined.load()), std::int64_t(refiner.blocked.load())};
        sum_over(part, counted);
        const auto refined = std::size_t(counted[0]);
        out.stats.passes = pass;
        out.stats.links_per_pass.push_back(links);
        out.stats.refined_per_pass.push_back(refined);
        out.stats.blocked += std::size_t(counted[1]);
        // On several processes every one checks each one's hierarchy against that one's budget,
        // so that all stop together, with the same message.
        const std::array<std::uint64_t, 2> memory = {h.bytes(), memory_budget(o.max_memory)};
        const std::vector<std::uint64_t> every = part.distributed() ? part.concatenate(memory)
                                                                     : std::vector<std::uint64_t>(memory.begin(), memory.end());
        for (std::size_t r = 0; r + 1 < every.size(); r += 2)
            if (every[r] > every[r + 1])
                throw ResourceError("hierarchical radiosity: the hierarchy and its " + std::to_string(links) + " links need " +
                                    format_bytes(double(every[r])) + (part.distributed() ? " on process " + std::to_string(r / 2) : "") +
                                    " after refinement pass " + std::to_string(pass) + ", more than the " + format_bytes(double(every[r + 1])) +
                                    " budget; raise --epsilon or --min-area, or --max-memory" + (part.distributed() ? ", or use more processes" : ""));
        // Done when a pass (after the first, which starts from E alone) refines fewer than
        // `settled` of the links: what the rest would change is below what the links err by.
        const bool last = (pass > 1 && double(refined) <= o.settled * double(links)) || pass == o.max_passes;
        const int before = record.iterations;
        // A loose solve that runs out of sweeps says the final one would too (the same rate, a
        // tighter tolerance): stop refining on a B that has not settled.
        if (!last) {
            rescale();
            stalled = !solve(loose, &scale);
        }
        if (say)
            std::fprintf(stderr, "hierarchical: pass %d: %zu links (%zu refined), %zu elements, %zu clusters, %d sweeps to %.3g, peak %s, %.1f s\n",
                         pass, links, refined, h.elements.size(), h.clusters.size(), record.iterations - before,
                         record.residuals.empty() ? 0.0 : record.residuals.back(), format_bytes(double(peak_resident_bytes())).c_str(),
                         std::chrono::duration<double>(Clock::now() - t).count());
        if (last || stalled) break;
    }

    rescale();
    double lo_sum = 1e300, hi_sum = -1e300;
    for (const std::uint32_t k : leaves)
        if (part.owns_patch(h.elements[k].patch)) lo_sum = std::min(lo_sum, row_sum[k]), hi_sum = std::max(hi_sum, row_sum[k]);
    lo_sum = -largest_over(part, -lo_sum), hi_sum = largest_over(part, hi_sum);
    out.stats.row_sum_min = lo_sum, out.stats.row_sum_max = hi_sum;
    out.stats.closure_scaled = closed;
    for (const std::uint32_t k : leaves) row_sum[k] *= scale[k];  // the sums as the solve uses them
    if (say && o.closure)
        std::fprintf(stderr, "hierarchical: %s: the links' row sums, %.6f to %.6f, scaled to %s\n",
                     closed ? "closed scene (every probe ray hit the front of a patch)" : "open scene", lo_sum, hi_sum,
                     closed ? "1" : "at most 1");
    record.converged = !stalled && solve(o.tol, &scale);

    // What the oracle leaves: per leaf, Σ of its bounds over the links it gathers through (its
    // own, its ancestors' and its clusters'), with the final B.
    std::vector<double> own_error(h.elements.size(), 0.0), cluster_error(h.clusters.size(), 0.0);
    tbb::parallel_for(std::size_t(0), h.elements.size(), [&](std::size_t k) {
        for (const Link &l : h.elements[k].links) own_error[k] += builder.error(NodeRef::element(static_cast<std::uint32_t>(k)), l);
    });
    tbb::parallel_for(std::size_t(0), h.clusters.size(), [&](std::size_t k) {
        for (const Link &l : h.clusters[k].links) cluster_error[k] += builder.error(NodeRef::cluster(static_cast<std::uint32_t>(k)), l);
    });

    // The solution on the leaves, in input-patch order, and per input patch; H as the last
    // sweep gathered it (scaled as B used it). On several processes each computes its own
    // patches' leaves, and every one gets them all (B every process has already).
    const auto n_leaves = static_cast<Eigen::Index>(leaves.size());
    out.B.resize(n_leaves, 3);
    out.H.resize(n_leaves, 3);
    out.row_sums.resize(n_leaves, 3);
    out.element_patch.resize(leaves.size());
    out.error_bound.resize(leaves.size());
    std::vector<Eigen::Index> first_leaf(h.patch_count() + 1, 0);  // patch p's leaves: [first_leaf[p], first_leaf[p + 1])
    for (Eigen::Index r = 0; r < n_leaves; ++r) {
        const std::uint32_t k = leaves[r];
        const Element &e = h.elements[k];
        first_leaf[e.patch + 1] = r + 1;
        for (int c = 0; c < 3; ++c) out.B(r, c) = e.B[c];
        out.element_patch[r] = e.patch;
        if (!part.owns_patch(e.patch)) continue;
        const RGB H = scale[k] * sweeper.leaf_H(k);
        for (int c = 0; c < 3; ++c) out.H(r, c) = H[c], out.row_sums(r, c) = row_sum[k];
        double bound = 0;
        for (std::uint32_t a = k; a != kNone; a = h.elements[a].parent) bound += own_error[a];
        for (std::uint32_t c = h.leaf_cluster[e.patch]; c != kNone; c = h.clusters[c].parent) bound += cluster_error[c];
        out.error_bound[r] = bound;
    }
    if (part.distributed()) {
        constexpr int kValues = 5;  // H (3), the row sum, the bound
        auto values = [&](Eigen::Index r) { return std::array<double *, kValues>{&out.H(r, 0), &out.H(r, 1), &out.H(r, 2), &out.row_sums(r, 0), &out.error_bound[r]}; };
        std::vector<std::uint64_t> mine;
        for (const std::uint32_t p : part.patches_of(part.me()))
            for (Eigen::Index r = first_leaf[p]; r < first_leaf[p + 1]; ++r)
                for (double *v : values(r)) mine.push_back(bits_of(*v));
        const std::vector<std::uint64_t> all = part.concatenate(mine);
        std::size_t at = 0;
        for (std::uint32_t q = 0; q < part.processes(); ++q)
            for (const std::uint32_t p : part.patches_of(q))
                for (Eigen::Index r = first_leaf[p]; r < first_leaf[p + 1]; ++r) {
                    for (double *v : values(r)) *v = double_of(all[at++]);
                    out.row_sums(r, 1) = out.row_sums(r, 2) = out.row_sums(r, 0);
                }
        CHECK_EQ(at, all.size());
    }
    out.patch_B.resize(h.patch_count(), 3);
    for (std::uint32_t p = 0; p < h.patch_count(); ++p)
        for (int c = 0; c < 3; ++c) out.patch_B(p, c) = h.elements[p].B[c];
    out.elements = leaf_mesh(h, leaves);

    // The bounds' area-weighted mean and largest, over the area-weighted mean of B.
    double error_sum = 0, error_max = 0, B_sum = 0;
    for (Eigen::Index r = 0; r < n_leaves; ++r) {
        const Element &leaf = h.elements[leaves[r]];
        const double bound = out.error_bound[r];
        error_sum += leaf.area * bound;
        error_max = std::max(error_max, bound);
        B_sum += leaf.area * max_component(leaf.B);
    }
    out.stats.error_estimate = B_sum > 0 ? error_sum / B_sum : 0.0;
    out.stats.error_bound_max = error_max;
    out.stats.error_bound_mean = error_sum / total_area;
    count_links(h, part, out.stats);
    out.stats.clusters = h.clusters.size();
    out.stats.elements = h.elements.size();
    out.stats.nodes = h.clusters.size() + h.elements.size();
    out.stats.leaves = leaves.size();
    out.stats.hierarchy_bytes = h.bytes();
    out.stats.processes = part.processes();
    out.stats.exchange_seconds = part.seconds(), out.stats.exchange_bytes = part.bytes_received();
    out.stats.peak_bytes = peak_resident_bytes();
    record.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    return out;
}

EnergyBalance energy_balance(const HierarchicalSolution &s, double m2) {
    EnergyBalance e;
    for (std::uint32_t k = 0; k < s.elements.radiating_patches; ++k) {
        const Patch &p = s.elements.patches[k];
        const Material &m = s.elements.surfaces[p.surface].material;
        for (int c = 0; c < 3; ++c) {
            e.emitted[c] += m2 * p.area * m.E[c];
            e.absorbed[c] += m2 * p.area * (1 - m.rho[c]) * s.H(k, c);
            e.escaped[c] += m2 * p.area * s.B(k, c) * (1 - s.row_sums(k, c));
        }
    }
    return e;
}

}  // namespace lambert::radiosity
