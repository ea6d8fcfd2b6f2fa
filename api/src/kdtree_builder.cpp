// SPDX-License-Identifier: MIT
// The scene compiler (fpgray/scene.hpp): checks the mesh, bounds its
// triangles, has the SAH k-d tree built (kdtree_sah_builder.cpp: pbrt-v3's
// buildTree, restated from shared/design/pbrt-v3-algorithms.md) and lays the
// result out as the card-RAM image of include/fpgray/hw.h.
#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "fpgray/error.hpp"
#include "fpgray/scene.hpp"
#include "kdtree_box.hpp"
#include "kdtree_build_memory.hpp"
#include "kdtree_edge_keys.hpp"
#include "kdtree_sah_builder.hpp"

namespace fpgray {
namespace {

using detail::Box;

int log2_int(int64_t v) { return 63 - __builtin_clzll(uint64_t(v)); }

// The build's threads: $FPGRAY_BUILD_THREADS, else every core. Only the speed
// depends on it, never the tree.
unsigned build_threads()
{
    const char *env = std::getenv("FPGRAY_BUILD_THREADS");
    if (env && *env) {
        char *end = nullptr;
        errno = 0;
        const long v = std::strtol(env, &end, 10);
        if (errno || *end || v < 1 || v > 1024)
            throw Error(ErrorCode::InvalidArgument,
                        std::string("FPGRAY_BUILD_THREADS=") + env +
                            ": not a thread count from 1 to 1024");
        return unsigned(v);
    }
    return std::max(1u, std::thread::hardware_concurrency());
}

}  // namespace

CompiledScene compile_scene(const Mesh &mesh, const BuildOptions &opt)
{
    const auto t0 = std::chrono::steady_clock::now();
    const size_t n = mesh.triangle_count();
    if (n == 0)
        throw Error(ErrorCode::BadScene, "the mesh has no triangles");
    if (mesh.indices.size() % 3 != 0)
        throw Error(ErrorCode::BadScene, "the index count is not a multiple of 3");
    static_assert(size_t(INT32_MAX) / 4 < detail::kMaxEdgePrims, "primitive numbers fit an edge");
    if (n > size_t(INT32_MAX) / 4)
        throw Error(ErrorCode::BadScene, "too many triangles: " + std::to_string(n));
    if (opt.isect_cost < 0 || opt.traversal_cost < 0 || !(opt.empty_bonus >= 0) ||
        !(opt.empty_bonus <= 1) || opt.max_prims < 0)
        throw Error(ErrorCode::InvalidArgument, "bad k-d tree build options");
    if (opt.max_depth > int(FPG_STACK_DEPTH))
        throw Error(ErrorCode::InvalidArgument,
                    "max_depth " + std::to_string(opt.max_depth) + " exceeds the card's " +
                        std::to_string(FPG_STACK_DEPTH) + " stack entries");
    int max_depth = opt.max_depth;
    if (max_depth <= 0)
        max_depth = int(std::round(8 + 1.3f * float(log2_int(int64_t(n)))));
    max_depth = std::min(max_depth, int(FPG_STACK_DEPTH));

    CompiledScene cs;
    std::vector<Box> prim_bounds;
    detail::reserve_huge(prim_bounds, n);
    Box world = Box::empty();
    detail::reserve_huge(cs.vertices_, 3 * n);
    for (size_t t = 0; t < n; ++t) {
        Box b = Box::empty();
        for (int k = 0; k < 3; ++k) {
            const uint32_t vi = mesh.indices[3 * t + size_t(k)];
            if (vi >= mesh.vertex_count())
                throw Error(ErrorCode::BadScene, "triangle " + std::to_string(t) +
                                                     " refers to vertex " + std::to_string(vi) +
                                                     " that does not exist");
            const float *p = &mesh.positions[3 * size_t(vi)];
            if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
                throw Error(ErrorCode::BadScene,
                            "triangle " + std::to_string(t) + " has a non-finite vertex");
            // the card's CHGSCN refuses bounds outside +-FPG_COORD_LIMIT
            // (hw.h): a scene it would not take is refused here, with the
            // triangle named, not at upload with a bare BAD_SCENE
            if (!(std::fabs(p[0]) < FPG_COORD_LIMIT) || !(std::fabs(p[1]) < FPG_COORD_LIMIT) ||
                !(std::fabs(p[2]) < FPG_COORD_LIMIT))
                throw Error(ErrorCode::BadScene,
                            "triangle " + std::to_string(t) +
                                " has a vertex coordinate beyond the card's limit of +-3.4e38");
            b.add(p);
            Vertex v;
            v.x = p[0];
            v.y = p[1];
            v.z = p[2];
            v.rsvd = 0;
            cs.vertices_.push_back(v);
        }
        prim_bounds.push_back(b);
        world.add(b);
    }

    detail::KdTree tree =
        detail::build_sah_kdtree(prim_bounds, world, opt, max_depth, build_threads());
    // the builder writes the public node, which is the card's (hw.h) byte
    // for byte (public_layout.cpp), so the arrays are handed over as they
    // are: a copy into fresh memory cost a tenth of a sponza build (the
    // copy and the page faults of its first writes)
    cs.nodes_ = std::move(tree.nodes);
    cs.prim_indices_ = std::move(tree.prim_indices);
    for (int k = 0; k < 3; ++k) {
        cs.bmin_[k] = world.lo[k];
        cs.bmax_[k] = world.hi[k];
    }

    BuildStats &st = cs.stats_;
    st.triangles = n;
    st.nodes = cs.nodes_.size();
    for (const auto &nd : cs.nodes_) {
        if (nd.flags == FPG_NODE_LEAF) {
            st.leaves++;
            st.empty_leaves += nd.nprims == 0;
            st.prim_references += nd.nprims;
            st.max_leaf_prims = std::max<size_t>(st.max_leaf_prims, nd.nprims);
        } else {
            st.interior_nodes++;
        }
    }
    st.max_depth_allowed = max_depth;
    st.depth = tree.depth;
    st.build_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return cs;
}

size_t CompiledScene::thesis_lines(int which) const
{
    switch (which) {
    case 0: return vertices_.size();
    case 1: return nodes_.size();
    default: return (prim_indices_.size() + FPG_PRIMIDX_PER_LINE - 1) / FPG_PRIMIDX_PER_LINE;
    }
}

size_t CompiledScene::ram_lines() const
{
    return thesis_lines(0) + thesis_lines(1) + std::max<size_t>(thesis_lines(2), 1);
}

static void put_lines(std::vector<RamLine> &out, size_t at, const void *src, size_t bytes)
{
    if (bytes)
        std::memcpy(&out[at], src, bytes);
}

std::vector<RamLine> CompiledScene::image(uint32_t first_line, SceneParams *scn) const
{
    std::vector<RamLine> out(ram_lines());
    std::memset(out.data(), 0, out.size() * sizeof(RamLine));
    const size_t nv = thesis_lines(0), nn = thesis_lines(1);
    put_lines(out, 0, vertices_.data(), nv * sizeof(RamLine));
    put_lines(out, nv, nodes_.data(), nn * sizeof(RamLine));
    for (size_t i = 0; i < prim_indices_.size(); ++i)
        out[nv + nn + i / FPG_PRIMIDX_PER_LINE].w[i % FPG_PRIMIDX_PER_LINE] = prim_indices_[i];
    if (scn) {
        std::memset(scn, 0, sizeof(*scn));
        for (int k = 0; k < 3; ++k) {
            scn->world_min[k] = bmin_[k];
            scn->world_max[k] = bmax_[k];
        }
        scn->flags = FPG_SCN_VALID;
        scn->root_node = 0;
        scn->root_word0 = nodes_[0].word0;
        scn->root_flags = nodes_[0].flags;
        scn->root_word2 = nodes_[0].word2;
        scn->prim_base = first_line;
        scn->node_base = first_line + uint32_t(nv);
        scn->primidx_base = first_line + uint32_t(nv + nn);
    }
    return out;
}

std::vector<RamLine> CompiledScene::thesis_block(int which, uint32_t first_line) const
{
    std::vector<RamLine> all = image(0, static_cast<SceneParams *>(nullptr));
    const size_t nv = thesis_lines(0), nn = thesis_lines(1);
    size_t begin = which == 0 ? 0 : which == 1 ? nv : nv + nn;
    size_t count = thesis_lines(which);
    std::vector<RamLine> out(count + 1, RamLine{});
    out[0].w[0] = first_line - 1;
    put_lines(out, 1, &all[begin], count * sizeof(RamLine));
    return out;
}

}  // namespace fpgray
