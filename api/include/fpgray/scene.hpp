// SPDX-License-Identifier: MIT
// The scene compiler: triangles -> pbrt-v3 SAH k-d tree -> the card-RAM
// image of include/fpgray/hw.h and the CHGSCN parameters that describe it.
#ifndef FPGRAY_SCENE_HPP
#define FPGRAY_SCENE_HPP

#include <cstddef>
#include <cstdint>
#include <vector>

#include "fpgray/api.hpp"
#include "fpgray/hw.h"
#include "fpgray/mesh.hpp"

namespace fpgray {

// pbrt-v3's KdTreeAccel parameters and defaults.
struct BuildOptions {
    int isect_cost = 80;
    int traversal_cost = 1;
    float empty_bonus = 0.5f;
    int max_prims = 1;
    // <= 0: pbrt's rule round(8 + 1.3 log2 N). Capped at FPG_STACK_DEPTH (85),
    // so traversal never needs more stack than the card has; larger values
    // are refused.
    int max_depth = -1;
};

struct BuildStats {
    size_t triangles = 0;
    size_t nodes = 0;
    size_t interior_nodes = 0;
    size_t leaves = 0;
    size_t empty_leaves = 0;
    size_t prim_references = 0;  // sum of nPrims over leaves
    size_t max_leaf_prims = 0;
    int max_depth_allowed = 0;   // the depth limit used
    int depth = 0;               // deepest leaf (root = 0)
    double build_seconds = 0;
};

class CompiledScene;
FPGRAY_API CompiledScene compile_scene(const Mesh &mesh, const BuildOptions &opt);

// A compiled scene, independent of where it goes in card RAM.
class FPGRAY_API CompiledScene {
public:
    const std::vector<fpg_node> &nodes() const { return nodes_; }
    const std::vector<uint32_t> &prim_indices() const { return prim_indices_; }
    const std::vector<fpg_vertex> &vertices() const { return vertices_; }  // 3 per triangle
    const float *bounds_min() const { return bmin_; }
    const float *bounds_max() const { return bmax_; }
    const BuildStats &stats() const { return stats_; }
    size_t triangle_count() const { return vertices_.size() / 3; }

    // Lines of card RAM the image takes: triangles, nodes, primitive indices.
    size_t ram_lines() const;
    // The image for RAM lines first_line .. first_line + ram_lines() - 1,
    // and the CHGSCN unit for it (slot set by the caller).
    std::vector<fpg_block> image(uint32_t first_line, fpg_chgscn *scn) const;
    // The three arrays as the thesis' loadScene() wants them: block 0 holds
    // the target line minus one in its first word, blocks 1.. the data.
    std::vector<fpg_block> thesis_block(int which, uint32_t first_line) const;  // 0 prims, 1 nodes, 2 indices
    size_t thesis_lines(int which) const;

private:
    friend CompiledScene compile_scene(const Mesh &, const BuildOptions &);
    std::vector<fpg_node> nodes_;
    std::vector<uint32_t> prim_indices_;
    std::vector<fpg_vertex> vertices_;
    float bmin_[3] = {0, 0, 0}, bmax_[3] = {0, 0, 0};
    BuildStats stats_;
};

// Build the tree (pbrt-v3 KdTreeAccel::buildTree, see
// shared/design/pbrt-v3-algorithms.md). Triangle i keeps primitive id i.
// Throws Error(BadScene) for an empty mesh, an index out of range or a
// non-finite vertex (naming the triangle), Error(InvalidArgument) for bad
// options. Degenerate triangles are accepted and never hit.
FPGRAY_API CompiledScene compile_scene(const Mesh &mesh,
                                       const BuildOptions &opt = BuildOptions());

}  // namespace fpgray

#endif
