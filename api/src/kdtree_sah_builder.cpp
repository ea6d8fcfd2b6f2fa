// SPDX-License-Identifier: MIT
// pbrt-v3's KdTreeAccel::buildTree (kdtree_sah_builder.hpp), with the same
// decisions in the same float arithmetic as pbrt, made faster without
// changing one of them:
//  - every primitive's six edges are packed once, up front, into 64-bit keys
//    (kdtree_edge_keys.hpp), so a node's edge array is filled by copying keys
//    and sorted as integers, by libstdc++'s std::sort restated
//    (kdtree_edge_sort.hpp): equal edges, whose order is the order of the
//    primitives in the leaves, end where pbrt's std::sort puts them;
//  - the sweep evaluates only the edges strictly inside the node;
//  - with threads > 1, the above child of a large node is built by another
//    thread into a tree of its own while this thread builds the below child,
//    and is spliced in after it: node numbers and primitive-index offsets
//    shifted, the result identical to one thread's;
//  - a large node's own steps (filling its edge arrays, the sort, the sweep,
//    the children's lists) are cut into parts for the threads that are idle
//    (kdtree_build_threads.hpp): at the top of the tree, before there are
//    subtrees enough for every thread, and wherever one subtree is done
//    before the others. Each part writes its own places, and the sweep's
//    parts are combined as one sweep would have found its minimum.
#include "kdtree_sah_builder.hpp"

#include <algorithm>
#include <limits>
#include <memory>

#include "kdtree_build_memory.hpp"
#include "kdtree_build_threads.hpp"
#include "kdtree_edge_keys.hpp"
#include "kdtree_edge_sort.hpp"
#include "kdtree_edge_sort_parallel.hpp"

namespace fpgray {
namespace detail {
namespace {

// Below this many primitives a subtree is not worth a thread of its own.
constexpr int kForkMinPrims = 2048;
// From this many primitives on, a node's own steps are cut into parts for
// idle threads (handing a part over costs microseconds; each step of such a
// node takes a hundred or more).
constexpr int kPartsMinPrims = 8192;

// What every thread of one build reads, and the count of idle threads.
struct BuildShared {
    explicit BuildShared(unsigned n_threads) : threads(n_threads) {}
    BuildOptions opt;
    // primitive p's edges on axis a: keys[a][2p] its start, keys[a][2p + 1]
    // its end. One array per axis: a node's fill reads one axis, and a
    // primitive's two keys then share a cache line (16 bytes, aligned)
    // instead of lying among the other axes' four.
    std::vector<EdgeKey> keys[3];
    BuildThreads threads;
};

// What pbrt's sweep over one axis of a node needs besides the edges.
struct SweepAxis {
    uint32_t lo_key, hi_key;    // the node's bounds on the axis, as float_order_bits
    float lo, hi;               // the same as floats
    float cap, rim;             // the products of the other two extents pbrt forms first
    float inv_total_sa;         // 1 / the node's surface area
    float isect_cost, traversal_cost, empty_bonus;
};

// The first edge of the lowest cost, and that cost.
struct SweepBest {
    float cost = std::numeric_limits<float>::infinity();
    int offset = -1;
};

// pbrt's SAH sweep over e[begin, end) of a node's sorted edges, n_below and
// n_above being pbrt's counts at begin: the first edge of the lowest cost
// below infinity, in pbrt's arithmetic. The edges are sorted, so the ones
// strictly inside (lo, hi), the only candidate planes, are one run: count
// past those at or below lo, sweep the run, stop at the first at or above
// hi. The comparisons on the keys are pbrt's float ones.
inline SweepBest sweep_edges(const EdgeKey *e, int begin, int end, int n_below, int n_above,
                             const SweepAxis &a)
{
    SweepBest best;
    int i = begin;
    // the counts without a branch on the edge's type, which is a coin toss
    for (; i < end && edge_order_bits(e[i]) <= a.lo_key; ++i) {
        const int is_end = edge_end_bit(e[i]);
        n_above -= is_end;
        n_below += 1 - is_end;
    }
    for (; i < end && edge_order_bits(e[i]) < a.hi_key; ++i) {
        const int is_end = edge_end_bit(e[i]);
        n_above -= is_end;
        const float edge_t = detail::edge_t(e[i]);
        const float below_sa = 2 * (a.cap + (edge_t - a.lo) * a.rim);
        const float above_sa = 2 * (a.cap + (a.hi - edge_t) * a.rim);
        const float p_below = below_sa * a.inv_total_sa;
        const float p_above = above_sa * a.inv_total_sa;
        const float eb = (n_above == 0 || n_below == 0) ? a.empty_bonus : 0;
        const float cost =
            a.traversal_cost +
            a.isect_cost * (1 - eb) * (p_below * float(n_below) + p_above * float(n_above));
        if (cost < best.cost) {
            best.cost = cost;
            best.offset = i;
        }
        n_below += 1 - is_end;
    }
    return best;
}

// The end edges in e[begin, end)
inline int count_ends(const EdgeKey *e, size_t begin, size_t end)
{
    int n = 0;
    for (size_t i = begin; i < end; ++i)
        n += edge_end_bit(e[i]);
    return n;
}

// Waits for a posted task however the scope is left (the task works on the
// scope's data).
class TaskWaiter {
public:
    explicit TaskWaiter(BuildThreads &threads) : threads_(threads) {}
    ~TaskWaiter()
    {
        if (!task)
            return;
        try {
            threads_.wait(*task);
        } catch (...) {
            // the scope is being left by another exception already
        }
    }
    TaskWaiter(const TaskWaiter &) = delete;
    TaskWaiter &operator=(const TaskWaiter &) = delete;

    BuildTask *task = nullptr;

private:
    BuildThreads &threads_;
};

// One thread's part of the tree: a subtree, numbered from its own root, and
// the scratch arrays pbrt's buildTree uses for it.
class SubtreeBuilder {
public:
    SubtreeBuilder(BuildShared &shared, size_t n_prims, int depth) : sh_(shared)
    {
        for (auto &e : edges_) {
            e.reset(new EdgeKey[2 * n_prims]);
            advise_huge_pages(e.get(), 2 * n_prims * sizeof(EdgeKey));
        }
        prims0_.reset(new int[n_prims]);
        const size_t n1 = size_t(depth + 1) * n_prims;
        prims1_.reset(new int[n1]);
        advise_huge_pages(prims1_.get(), n1 * sizeof(int));
        // pbrt's defaults make 6-14 nodes and 11-23 leaf references per
        // primitive on the meshes at hand (bathroom, bunny, sponza); room
        // for them up front saves copying ever larger arrays (untouched room
        // costs address space only)
        reserve_huge(nodes, 16 * n_prims + 1);
        reserve_huge(prim_indices, 24 * n_prims);
    }

    void build(const Box &bounds, const int *prim_nums, int n_prims, int depth, int bad_refines,
               int level)
    {
        build_tree(0, bounds, prim_nums, n_prims, depth, prims0_.get(), prims1_.get(), bad_refines,
                   level);
    }

    std::vector<KdNode> nodes;
    std::vector<uint32_t> prim_indices;
    int deepest = 0;

private:
    void init_leaf(int node, const int *prim_nums, int np)
    {
        KdNode &nd = nodes[size_t(node)];
        nd.flags = kLeafNode;
        nd.nprims = uint32_t(np);
        if (np == 0) {
            nd.one_primitive = 0;
        } else if (np == 1) {
            nd.one_primitive = uint32_t(prim_nums[0]);
        } else {
            nd.primidx_offset = uint32_t(prim_indices.size());
            for (int i = 0; i < np; ++i)
                prim_indices.push_back(uint32_t(prim_nums[i]));
        }
    }

    // Append a subtree built from node number nodes.size() on.
    void splice(const SubtreeBuilder &sub)
    {
        const uint32_t node_base = uint32_t(nodes.size());
        const uint32_t index_base = uint32_t(prim_indices.size());
        nodes.reserve(nodes.size() + sub.nodes.size());
        for (KdNode nd : sub.nodes) {
            if (nd.flags != kLeafNode)
                nd.above_child += node_base;
            else if (nd.nprims > 1)
                nd.primidx_offset += index_base;
            nodes.push_back(nd);
        }
        prim_indices.insert(prim_indices.end(), sub.prim_indices.begin(), sub.prim_indices.end());
        deepest = std::max(deepest, sub.deepest);
    }

    // The edges of prim_nums on axis, in the order pbrt's sort leaves them;
    // null if none lies strictly between the node's bounds lo_key and hi_key
    // (as float_order_bits): pbrt's sweep finds no split to cost on such an
    // axis, whatever the order, so its sort is skipped. On sponza that is
    // nearly half of the edges pbrt sorts: nodes of coplanar or overlapping
    // triangles that become leaves, and the axes tried in vain before a split.
    const EdgeKey *sorted_edges(int axis, const int *prim_nums, int n_prims, uint32_t lo_key,
                                uint32_t hi_key)
    {
        EdgeKey *e = edges_[axis].get();
        const EdgeKey *keys = sh_.keys[axis].data();
        // lo_key < t < hi_key as one unsigned comparison: t - lo_key - 1
        // wraps around for t <= lo_key
        const uint32_t width = hi_key > lo_key ? hi_key - lo_key - 1 : 0;
        auto fill = [=](size_t begin, size_t end) {
            bool inside = false;
            for (size_t i = begin; i < end; ++i) {
                const EdgeKey *k = keys + 2 * size_t(prim_nums[i]);
                const EdgeKey start = k[0], stop = k[1];
                e[2 * i] = start;
                e[2 * i + 1] = stop;
                inside |= (edge_order_bits(start) - lo_key - 1 < width) |
                          (edge_order_bits(stop) - lo_key - 1 < width);
            }
            return inside;
        };
        bool inside = false;
        if (n_prims < kPartsMinPrims) {
            inside = fill(0, size_t(n_prims));
        } else {
            ThreadTeam team(sh_.threads, ThreadTeam::kMaxParts);
            bool part_inside[ThreadTeam::kMaxParts] = {};
            team.run([&](int p, int parts) {
                part_inside[p] = fill(part_begin(size_t(n_prims), p, parts),
                                      part_begin(size_t(n_prims), p + 1, parts));
            });
            for (int p = 0; p < team.parts(); ++p)
                inside |= part_inside[p];
        }
        if (!inside)
            return nullptr;
        if (n_prims < kPartsMinPrims)
            sort_edges(e, e + 2 * n_prims);
        else
            sort_edges_parallel(e, e + 2 * n_prims, sh_.threads);
        return e;
    }

    // pbrt's sweep of a node's sorted edges e on one axis; on a large node
    // in parts, each starting from pbrt's counts at its first edge (the
    // starts and ends before it), their minima combined in order, as the
    // one sweep would have kept the first of the lowest cost.
    SweepBest sweep(const EdgeKey *e, int n_prims, const SweepAxis &a)
    {
        const int n_edges = 2 * n_prims;
        if (n_prims < kPartsMinPrims)
            return sweep_edges(e, 0, n_edges, 0, n_prims, a);
        ThreadTeam team(sh_.threads, ThreadTeam::kMaxParts);
        const int parts = team.parts();
        if (parts == 1)
            return sweep_edges(e, 0, n_edges, 0, n_prims, a);
        int ends[ThreadTeam::kMaxParts + 1] = {};
        team.run([&](int p, int n) {
            ends[p + 1] = count_ends(e, part_begin(size_t(n_edges), p, n),
                                     part_begin(size_t(n_edges), p + 1, n));
        });
        SweepBest best[ThreadTeam::kMaxParts];
        team.run([&](int p, int n) {
            const int begin = int(part_begin(size_t(n_edges), p, n));
            const int end = int(part_begin(size_t(n_edges), p + 1, n));
            int ends_before = 0;
            for (int q = 1; q <= p; ++q)
                ends_before += ends[q];
            const int starts_before = begin - ends_before;
            best[p] = sweep_edges(e, begin, end, starts_before, n_prims - ends_before, a);
        });
        SweepBest out;
        for (int p = 0; p < parts; ++p)
            if (best[p].cost < out.cost)
                out = best[p];
        return out;
    }

    // The children's primitives, in the order of their edges: the starts
    // before the split edge e[split] go below, the ends after it above. On
    // a large node in parts, each writing from where the counts of the
    // parts before it say.
    void split_prims(const EdgeKey *e, int n_prims, int split, int *below, int &n_below,
                     int *above, int &n_above)
    {
        const int n_edges = 2 * n_prims;
        // every edge's primitive is written, and the pointer moves on only
        // for the wanted type: no branch on the type, which is a coin toss.
        // The loops end at the last wanted edge, so nothing is written past
        // a list's last place (which a part's neighbour may be writing).
        auto last_wanted = [e](int begin, int end, int want_end) {
            while (end > begin && edge_end_bit(e[end - 1]) != want_end)
                --end;
            return end;
        };
        auto write = [=](int begin, int end, int *b, int *a) {
            const int mid = std::min(std::max(split, begin), end);
            for (int i = begin, stop = last_wanted(begin, mid, 0); i < stop; ++i) {
                *b = edge_prim(e[i]);
                b += 1 - edge_end_bit(e[i]);
            }
            const int after = std::max(mid, split + 1);
            for (int i = after, stop = last_wanted(after, end, 1); i < stop; ++i) {
                *a = edge_prim(e[i]);
                a += edge_end_bit(e[i]);
            }
            return std::make_pair(b, a);
        };
        if (n_prims < kPartsMinPrims) {
            const auto ends = write(0, n_edges, below, above);
            n_below = int(ends.first - below);
            n_above = int(ends.second - above);
            return;
        }
        ThreadTeam team(sh_.threads, ThreadTeam::kMaxParts);
        int n_b[ThreadTeam::kMaxParts + 1] = {}, n_a[ThreadTeam::kMaxParts + 1] = {};
        team.run([&](int p, int n) {
            const int begin = int(part_begin(size_t(n_edges), p, n));
            const int end = int(part_begin(size_t(n_edges), p + 1, n));
            for (int i = begin; i < end; ++i) {
                const bool is_end = edge_is_end(e[i]);
                n_b[p + 1] += (i < split && !is_end) ? 1 : 0;
                n_a[p + 1] += (i > split && is_end) ? 1 : 0;
            }
        });
        for (int p = 1; p <= team.parts(); ++p) {
            n_b[p] += n_b[p - 1];
            n_a[p] += n_a[p - 1];
        }
        team.run([&](int p, int n) {
            write(int(part_begin(size_t(n_edges), p, n)), int(part_begin(size_t(n_edges), p + 1, n)),
                  below + n_b[p], above + n_a[p]);
        });
        n_below = n_b[team.parts()];
        n_above = n_a[team.parts()];
    }

    void build_tree(int node_num, const Box &node_bounds, const int *prim_nums, int n_prims,
                    int depth, int *prims0, int *prims1, int bad_refines, int level)
    {
        if (size_t(node_num) == nodes.size())
            nodes.push_back(KdNode{});
        deepest = std::max(deepest, level);
        const BuildOptions &opt = sh_.opt;
        if (n_prims <= opt.max_prims || depth == 0) {
            init_leaf(node_num, prim_nums, n_prims);
            return;
        }

        // pbrt's split choice: the SAH sweep over the sorted edges of the
        // widest axis, then of the other two while no split is found
        int best_axis = -1, best_offset = -1;
        float best_cost = std::numeric_limits<float>::infinity();
        const float old_cost = float(opt.isect_cost) * float(n_prims);
        const float total_sa = node_bounds.surface_area();
        const float inv_total_sa = 1 / total_sa;
        float d[3];
        for (int k = 0; k < 3; ++k)
            d[k] = node_bounds.hi[k] - node_bounds.lo[k];
        const EdgeKey *best_edges = nullptr;
        // pbrt retries twice, on the next axis, while no split was found
        int axis = node_bounds.maximum_extent();
        for (int tries = 0; tries < 3 && best_axis == -1; ++tries, axis = (axis + 1) % 3) {
            const float lo = node_bounds.lo[axis], hi = node_bounds.hi[axis];
            const uint32_t lo_key = float_order_bits(lo), hi_key = float_order_bits(hi);
            const EdgeKey *e = sorted_edges(axis, prim_nums, n_prims, lo_key, hi_key);
            if (!e)
                continue;
            const int o0 = (axis + 1) % 3, o1 = (axis + 2) % 3;
            SweepAxis a;
            a.lo_key = lo_key;
            a.hi_key = hi_key;
            a.lo = lo;
            a.hi = hi;
            // the products pbrt's expression forms first, formed once
            a.cap = d[o0] * d[o1];
            a.rim = d[o0] + d[o1];
            a.inv_total_sa = inv_total_sa;
            a.isect_cost = float(opt.isect_cost);
            a.traversal_cost = float(opt.traversal_cost);
            a.empty_bonus = opt.empty_bonus;
            // pbrt goes on to the next axis only while no split was found,
            // so best_cost is still infinite here
            const SweepBest b = sweep(e, n_prims, a);
            if (b.offset >= 0) {
                best_cost = b.cost;
                best_axis = axis;
                best_offset = b.offset;
                best_edges = e;
            }
        }

        if (best_cost > old_cost)
            ++bad_refines;
        if ((best_cost > 4 * old_cost && n_prims < 16) || best_axis == -1 || bad_refines == 3) {
            init_leaf(node_num, prim_nums, n_prims);
            return;
        }

        // the children's primitives, in the order of their edges
        const EdgeKey *e = best_edges;
        int n0 = 0, n1 = 0;
        split_prims(e, n_prims, best_offset, prims0, n0, prims1, n1);

        const float t_split = edge_t(e[best_offset]);
        Box b0 = node_bounds, b1 = node_bounds;
        b0.hi[best_axis] = b1.lo[best_axis] = t_split;

        // the above child on another thread, if one is idle
        std::unique_ptr<SubtreeBuilder> above;
        std::unique_ptr<int[]> above_prims;
        auto build_above = [&, n1, depth, bad_refines, level](int) {
            above->build(b1, above_prims.get(), n1, depth - 1, bad_refines, level + 1);
        };
        BuildTask above_task;
        TaskWaiter waiter(sh_.threads);
        if (n1 >= kForkMinPrims && sh_.threads.take()) {
            try {
                above.reset(new SubtreeBuilder(sh_, size_t(n1), depth - 1));
                above_prims.reset(new int[size_t(n1)]);
                std::copy(prims1, prims1 + n1, above_prims.get());
                above_task.set(build_above);
                sh_.threads.post(above_task);
                waiter.task = &above_task;
            } catch (...) {
                sh_.threads.give();
                above.reset();
            }
        }

        build_tree(node_num + 1, b0, prims0, n0, depth - 1, prims0, prims1 + n_prims, bad_refines,
                   level + 1);
        const int above_child = int(nodes.size());
        KdNode &nd = nodes[size_t(node_num)];
        nd.split = t_split;
        nd.flags = uint32_t(best_axis);
        nd.above_child = uint32_t(above_child);
        if (!above) {
            build_tree(above_child, b1, prims1, n1, depth - 1, prims0, prims1 + n_prims,
                       bad_refines, level + 1);
            return;
        }
        // this thread is idle while it waits: it runs other tasks meanwhile
        waiter.task = nullptr;
        sh_.threads.wait(above_task);
        splice(*above);
    }

    BuildShared &sh_;
    std::unique_ptr<EdgeKey[]> edges_[3];
    std::unique_ptr<int[]> prims0_, prims1_;
};

}  // namespace

KdTree build_sah_kdtree(const std::vector<Box> &prim_bounds, const Box &world,
                        const BuildOptions &opt, int max_depth, unsigned threads)
{
    const size_t n = prim_bounds.size();
    // a build too small to fork anything starts no workers (a thread's
    // start and join cost more than such a build)
    BuildShared sh(n >= size_t(kForkMinPrims) ? std::max(1u, threads) : 1u);
    sh.opt = opt;
    for (int axis = 0; axis < 3; ++axis) {
        std::vector<EdgeKey> &k = sh.keys[axis];
        reserve_huge(k, 2 * n);
        for (size_t p = 0; p < n; ++p) {
            k.push_back(make_edge(prim_bounds[p].lo[axis], uint32_t(p), false));
            k.push_back(make_edge(prim_bounds[p].hi[axis], uint32_t(p), true));
        }
    }
    std::unique_ptr<int[]> prim_nums(new int[n]);
    for (size_t i = 0; i < n; ++i)
        prim_nums[i] = int(i);

    SubtreeBuilder root(sh, n, max_depth);
    root.build(world, prim_nums.get(), int(n), max_depth, 0, 0);
    KdTree out;
    out.nodes = std::move(root.nodes);
    out.prim_indices = std::move(root.prim_indices);
    out.depth = root.deepest;
    return out;
}

}  // namespace detail
}  // namespace fpgray
