// SPDX-License-Identifier: MIT
// pbrt-v3's SAH k-d tree build (KdTreeAccel::buildTree) producing the card's
// nodes (include/fpgray/hw.h): the node array in pbrt's depth-first order,
// the primitive indices of the leaves in pbrt's order. Any number of threads
// give the same tree, byte for byte, as one thread (and as the builder before
// issue 12, tests/api/reference_kdtree_builder.cpp): subtrees built in
// parallel are spliced back where one thread would have put them.
#ifndef FPGRAY_KDTREE_SAH_BUILDER_HPP
#define FPGRAY_KDTREE_SAH_BUILDER_HPP

#include <cstdint>
#include <vector>

#include "fpgray/hw.h"
#include "fpgray/scene.hpp"
#include "kdtree_box.hpp"

namespace fpgray {
namespace detail {

struct KdTree {
    std::vector<KdNode> nodes;  // the card's fpg_node, byte for byte (public_layout.cpp)
    std::vector<uint32_t> prim_indices;
    int depth = 0;  // the deepest leaf (root = 0)
};

// prim_bounds[i] bounds primitive i (fewer than kMaxEdgePrims of them),
// world bounds them all; max_depth is the depth limit already resolved
// (pbrt's rule applied by the caller); threads >= 1.
KdTree build_sah_kdtree(const std::vector<Box> &prim_bounds, const Box &world,
                        const BuildOptions &opt, int max_depth, unsigned threads);

}  // namespace detail
}  // namespace fpgray

#endif
