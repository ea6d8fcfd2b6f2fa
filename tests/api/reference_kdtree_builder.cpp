// SPDX-License-Identifier: MIT
// The pre-issue-12 builder of api/src/kdtree_builder.cpp, unchanged but for
// its interface (reference_kdtree_builder.hpp). Compiled with
// -ffp-contract=off like the library, so its float arithmetic is pbrt's.
#include "reference_kdtree_builder.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

namespace fpgtest {
namespace {

using fpgray::BuildOptions;

struct Box {
    float lo[3], hi[3];
    static Box empty()
    {
        Box b;
        for (int k = 0; k < 3; ++k) {
            b.lo[k] = std::numeric_limits<float>::max();
            b.hi[k] = std::numeric_limits<float>::lowest();
        }
        return b;
    }
    void add(const float *p)
    {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], p[k]);
            hi[k] = std::max(hi[k], p[k]);
        }
    }
    void add(const Box &b)
    {
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], b.lo[k]);
            hi[k] = std::max(hi[k], b.hi[k]);
        }
    }
    float surface_area() const
    {
        const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
        return 2 * (dx * dy + dx * dz + dy * dz);
    }
    int maximum_extent() const
    {
        const float dx = hi[0] - lo[0], dy = hi[1] - lo[1], dz = hi[2] - lo[2];
        if (dx > dy && dx > dz)
            return 0;
        return dy > dz ? 1 : 2;
    }
};

enum class EdgeType { Start = 0, End = 1 };

struct BoundEdge {
    float t;
    int prim;
    EdgeType type;
};

int log2_int(int64_t v) { return 63 - __builtin_clzll(uint64_t(v)); }

class Builder {
public:
    Builder(const BuildOptions &opt, std::vector<Box> &&prim_bounds, int max_depth)
        : opt_(opt), bounds_(std::move(prim_bounds)), max_depth_(max_depth)
    {
    }

    void build(const Box &world)
    {
        const size_t n = bounds_.size();
        for (auto &e : edges_)
            e.reset(new BoundEdge[2 * n]);
        prims0_.reset(new int[n]);
        prims1_.reset(new int[size_t(max_depth_ + 1) * n]);
        std::unique_ptr<int[]> prim_nums(new int[n]);
        for (size_t i = 0; i < n; ++i)
            prim_nums[i] = int(i);
        build_tree(0, world, prim_nums.get(), int(n), max_depth_, prims0_.get(), prims1_.get(), 0,
                   0);
    }

    std::vector<fpg_node> nodes;
    std::vector<uint32_t> prim_indices;
    int deepest = 0;

private:
    void init_leaf(int node, const int *prim_nums, int np)
    {
        fpg_node &nd = nodes[size_t(node)];
        nd.flags = FPG_NODE_LEAF;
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

    void build_tree(int node_num, const Box &node_bounds, const int *prim_nums, int n_prims,
                    int depth, int *prims0, int *prims1, int bad_refines, int level)
    {
        // the node array grows as pbrt's: max(2 * allocated, 512)
        if (size_t(node_num) == nodes.size()) {
            if (nodes.size() == nodes.capacity())
                nodes.reserve(std::max<size_t>(2 * nodes.capacity(), 512));
            nodes.push_back(fpg_node{});
        }
        deepest = std::max(deepest, level);
        if (n_prims <= opt_.max_prims || depth == 0) {
            init_leaf(node_num, prim_nums, n_prims);
            return;
        }

        int best_axis = -1, best_offset = -1;
        float best_cost = std::numeric_limits<float>::infinity();
        const float old_cost = float(opt_.isect_cost) * float(n_prims);
        const float total_sa = node_bounds.surface_area();
        const float inv_total_sa = 1 / total_sa;
        float d[3];
        for (int k = 0; k < 3; ++k)
            d[k] = node_bounds.hi[k] - node_bounds.lo[k];
        int axis = node_bounds.maximum_extent();
        int retries = 0;

        for (;;) {
            BoundEdge *e = edges_[axis].get();
            for (int i = 0; i < n_prims; ++i) {
                const int pn = prim_nums[i];
                const Box &b = bounds_[size_t(pn)];
                e[2 * i] = BoundEdge{b.lo[axis], pn, EdgeType::Start};
                e[2 * i + 1] = BoundEdge{b.hi[axis], pn, EdgeType::End};
            }
            std::sort(e, e + 2 * n_prims, [](const BoundEdge &e0, const BoundEdge &e1) {
                if (e0.t == e1.t)
                    return int(e0.type) < int(e1.type);
                return e0.t < e1.t;
            });
            int n_below = 0, n_above = n_prims;
            for (int i = 0; i < 2 * n_prims; ++i) {
                if (e[i].type == EdgeType::End)
                    --n_above;
                const float edge_t = e[i].t;
                if (edge_t > node_bounds.lo[axis] && edge_t < node_bounds.hi[axis]) {
                    const int o0 = (axis + 1) % 3, o1 = (axis + 2) % 3;
                    const float below_sa =
                        2 * (d[o0] * d[o1] + (edge_t - node_bounds.lo[axis]) * (d[o0] + d[o1]));
                    const float above_sa =
                        2 * (d[o0] * d[o1] + (node_bounds.hi[axis] - edge_t) * (d[o0] + d[o1]));
                    const float p_below = below_sa * inv_total_sa;
                    const float p_above = above_sa * inv_total_sa;
                    const float eb = (n_above == 0 || n_below == 0) ? opt_.empty_bonus : 0;
                    const float cost =
                        float(opt_.traversal_cost) +
                        float(opt_.isect_cost) * (1 - eb) *
                            (p_below * float(n_below) + p_above * float(n_above));
                    if (cost < best_cost) {
                        best_cost = cost;
                        best_axis = axis;
                        best_offset = i;
                    }
                }
                if (e[i].type == EdgeType::Start)
                    ++n_below;
            }
            if (best_axis == -1 && retries < 2) {
                ++retries;
                axis = (axis + 1) % 3;
                continue;
            }
            break;
        }

        if (best_cost > old_cost)
            ++bad_refines;
        if ((best_cost > 4 * old_cost && n_prims < 16) || best_axis == -1 || bad_refines == 3) {
            init_leaf(node_num, prim_nums, n_prims);
            return;
        }

        const BoundEdge *e = edges_[best_axis].get();
        int n0 = 0, n1 = 0;
        for (int i = 0; i < best_offset; ++i)
            if (e[i].type == EdgeType::Start)
                prims0[n0++] = e[i].prim;
        for (int i = best_offset + 1; i < 2 * n_prims; ++i)
            if (e[i].type == EdgeType::End)
                prims1[n1++] = e[i].prim;

        const float t_split = e[best_offset].t;
        Box b0 = node_bounds, b1 = node_bounds;
        b0.hi[best_axis] = b1.lo[best_axis] = t_split;
        build_tree(node_num + 1, b0, prims0, n0, depth - 1, prims0, prims1 + n_prims, bad_refines,
                   level + 1);
        const int above_child = int(nodes.size());
        fpg_node &nd = nodes[size_t(node_num)];
        nd.split = t_split;
        nd.flags = uint32_t(best_axis);
        nd.above_child = uint32_t(above_child);
        build_tree(above_child, b1, prims1, n1, depth - 1, prims0, prims1 + n_prims, bad_refines,
                   level + 1);
    }

    BuildOptions opt_;
    std::vector<Box> bounds_;
    int max_depth_;
    std::unique_ptr<BoundEdge[]> edges_[3];
    std::unique_ptr<int[]> prims0_, prims1_;
};

}  // namespace

ReferenceTree reference_kdtree(const fpgray::Mesh &mesh, const BuildOptions &opt)
{
    const size_t n = mesh.triangle_count();
    int max_depth = opt.max_depth;
    if (max_depth <= 0)
        max_depth = int(std::round(8 + 1.3f * float(log2_int(int64_t(n)))));
    max_depth = std::min(max_depth, int(FPG_STACK_DEPTH));
    std::vector<Box> prim_bounds(n);
    Box world = Box::empty();
    for (size_t t = 0; t < n; ++t) {
        Box b = Box::empty();
        for (int k = 0; k < 3; ++k)
            b.add(mesh.vertex(t, k));
        prim_bounds[t] = b;
        world.add(b);
    }
    Builder builder(opt, std::move(prim_bounds), max_depth);
    builder.build(world);
    ReferenceTree out;
    out.nodes = std::move(builder.nodes);
    out.prim_indices = std::move(builder.prim_indices);
    for (int k = 0; k < 3; ++k) {
        out.world_min[k] = world.lo[k];
        out.world_max[k] = world.hi[k];
    }
    out.max_depth = max_depth;
    out.depth = builder.deepest;
    return out;
}

}  // namespace fpgtest
