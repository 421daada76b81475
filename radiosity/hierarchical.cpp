// Hierarchical radiosity with clustering: refinement passes, Jacobi sweeps with push–pull, and
// the solution on the leaves (hierarchical.h).
#include "radiosity/hierarchical.h"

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

#include <atomic>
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

/// One refinement pass: every node's links, checked against the oracle with B as it is, split
/// where too coarse; a node's links are handled by one task, in their order, and its children
/// (handed the links split at the receiver's side) are handled after it, in parallel.
class Refiner {
  public:
    Refiner(Hierarchy &h, LinkBuilder &builder, double threshold) : h_(h), builder_(builder), threshold_(threshold) {}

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
                refined.fetch_add(1, std::memory_order_relaxed);
            } else {
                const LinkBuilder::Outcome out = builder_.evaluate(R, l.source, threshold_);
                d = out.decision;
                if (d == LinkBuilder::Decision::accept) {
                    if (out.blocked) blocked.fetch_add(1, std::memory_order_relaxed);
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
};

/// Jacobi sweeps with push–pull over the hierarchy's links.
class Sweeper {
  public:
    explicit Sweeper(Hierarchy &h) : h_(h) {}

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
        else if (n == 1) change_[0] = push(0, RGB(0.0));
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

    Hierarchy &h_;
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

void count_links(const Hierarchy &h, HierarchicalStats &s) {
    auto add = [&](const std::vector<Link> &links) {
        for (const Link &l : links) {
            ++s.links;
            switch (l.kind) {
                case LinkKind::element_element: ++s.element_links; break;
                case LinkKind::element_cluster: ++s.element_cluster_links; break;
                case LinkKind::cluster_element: ++s.cluster_element_links; break;
                case LinkKind::cluster_cluster: ++s.cluster_cluster_links; break;
            }
            (l.sight == Sight::partial ? s.partial : l.sight == Sight::full ? s.full : s.hidden) += 1;
        }
    };
    for (const Cluster &c : h.clusters) add(c.links);
    for (const Element &e : h.elements) add(e.links);
}

std::size_t link_count(const Hierarchy &h) {
    std::size_t n = 0;
    for (const Cluster &c : h.clusters) n += c.links.size();
    for (const Element &e : h.elements) n += e.links.size();
    return n;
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
    Probe probed = probe(h, visibility, o.seed);
    h.set_exposure(std::move(probed.exposure));
    if (h.root.is_cluster()) h.clusters[0].links.push_back(Link{h.root});

    Sweeper sweeper(h);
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
        for (const std::uint32_t k : leaves) row_sum[k] = sweeper.leaf_H(k).x;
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
        Refiner refiner(h, builder, threshold);
        refiner.run();
        const std::size_t links = link_count(h);
        out.stats.passes = pass;
        out.stats.links_per_pass.push_back(links);
        out.stats.refined_per_pass.push_back(refiner.refined.load());
        out.stats.blocked += refiner.blocked.load();
        const std::size_t bytes = h.bytes(), budget = memory_budget(o.max_memory);
        if (bytes > budget)
            throw ResourceError("hierarchical radiosity: the hierarchy and its " + std::to_string(links) + " links need " +
                                format_bytes(double(bytes)) + " after refinement pass " + std::to_string(pass) + ", more than the " +
                                format_bytes(double(budget)) + " budget; raise --epsilon or --min-area, or --max-memory");
        // Done when a pass (after the first, which starts from E alone) refines fewer than
        // `settled` of the links: what the rest would change is below what the links err by.
        const bool last = (pass > 1 && double(refiner.refined.load()) <= o.settled * double(links)) || pass == o.max_passes;
        const int before = record.iterations;
        // A loose solve that runs out of sweeps says the final one would too (the same rate, a
        // tighter tolerance): stop refining on a B that has not settled.
        if (!last) {
            rescale();
            stalled = !solve(loose, &scale);
        }
        if (say)
            std::fprintf(stderr, "hierarchical: pass %d: %zu links (%zu refined), %zu elements, %zu clusters, %d sweeps to %.3g, peak %s, %.1f s\n",
                         pass, links, refiner.refined.load(), h.elements.size(), h.clusters.size(), record.iterations - before,
                         record.residuals.empty() ? 0.0 : record.residuals.back(), format_bytes(double(peak_resident_bytes())).c_str(),
                         std::chrono::duration<double>(Clock::now() - t).count());
        if (last || stalled) break;
    }

    rescale();
    double lo_sum = 1e300, hi_sum = -1e300;
    for (const std::uint32_t k : leaves) lo_sum = std::min(lo_sum, row_sum[k]), hi_sum = std::max(hi_sum, row_sum[k]);
    out.stats.row_sum_min = lo_sum, out.stats.row_sum_max = hi_sum;
    out.stats.closure_scaled = closed;
    for (const std::uint32_t k : leaves) row_sum[k] *= scale[k];  // the sums as the solve uses them
    if (say && o.closure)
        std::fprintf(stderr, "hierarchical: %s: the links' row sums, %.6f to %.6f, scaled to %s\n",
                     closed ? "closed scene (every probe ray hit the front of a patch)" : "open scene", lo_sum, hi_sum,
                     closed ? "1" : "at most 1");
    record.converged = !stalled && solve(o.tol, &scale);

    // The solution on the leaves, in input-patch order, and per input patch; H as the last
    // sweep gathered it (scaled as B used it).
    const auto n_leaves = static_cast<Eigen::Index>(leaves.size());
    out.B.resize(n_leaves, 3);
    out.H.resize(n_leaves, 3);
    out.row_sums.resize(n_leaves, 3);
    out.element_patch.resize(leaves.size());
    for (Eigen::Index r = 0; r < n_leaves; ++r) {
        const std::uint32_t k = leaves[r];
        const Element &e = h.elements[k];
        const RGB H = scale[k] * sweeper.leaf_H(k);
        for (int c = 0; c < 3; ++c) out.B(r, c) = e.B[c], out.H(r, c) = H[c], out.row_sums(r, c) = row_sum[k];
        out.element_patch[r] = e.patch;
    }
    out.patch_B.resize(h.patch_count(), 3);
    for (std::uint32_t p = 0; p < h.patch_count(); ++p)
        for (int c = 0; c < 3; ++c) out.patch_B(p, c) = h.elements[p].B[c];
    out.elements = leaf_mesh(h, leaves);

    // What the oracle leaves: per leaf, Σ of its bounds over the links it gathers through (its
    // own, its ancestors' and its clusters'), with the final B; their area-weighted mean and
    // largest, over the area-weighted mean of B.
    std::vector<double> own_error(h.elements.size(), 0.0), cluster_error(h.clusters.size(), 0.0);
    tbb::parallel_for(std::size_t(0), h.elements.size(), [&](std::size_t k) {
        for (const Link &l : h.elements[k].links) own_error[k] += builder.error(NodeRef::element(static_cast<std::uint32_t>(k)), l);
    });
    tbb::parallel_for(std::size_t(0), h.clusters.size(), [&](std::size_t k) {
        for (const Link &l : h.clusters[k].links) cluster_error[k] += builder.error(NodeRef::cluster(static_cast<std::uint32_t>(k)), l);
    });
    double error_sum = 0, error_max = 0, B_sum = 0;
    out.error_bound.resize(leaves.size());
    for (Eigen::Index r = 0; r < n_leaves; ++r) {
        const Element &leaf = h.elements[leaves[r]];
        double bound = 0;
        for (std::uint32_t k = leaves[r]; k != kNone; k = h.elements[k].parent) bound += own_error[k];
        for (std::uint32_t c = h.leaf_cluster[leaf.patch]; c != kNone; c = h.clusters[c].parent) bound += cluster_error[c];
        out.error_bound[r] = bound;
        error_sum += leaf.area * bound;
        error_max = std::max(error_max, bound);
        B_sum += leaf.area * max_component(leaf.B);
    }
    out.stats.error_estimate = B_sum > 0 ? error_sum / B_sum : 0.0;
    out.stats.error_bound_max = error_max;
    out.stats.error_bound_mean = error_sum / total_area;
    count_links(h, out.stats);
    out.stats.clusters = h.clusters.size();
    out.stats.elements = h.elements.size();
    out.stats.nodes = h.clusters.size() + h.elements.size();
    out.stats.leaves = leaves.size();
    out.stats.hierarchy_bytes = h.bytes();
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
