// SPDX-License-Identifier: MIT
// The scene compiler's k-d tree builder as it was before issue 12 (a sort of
// every node's edges with std::sort, as pbrt-v3 does), kept as the oracle of
// the fast builder: both must produce the same tree, node for node and
// primitive index for primitive index. Test-only; never linked into the
// library.
#ifndef FPGRAY_TEST_REFERENCE_KDTREE_BUILDER_HPP
#define FPGRAY_TEST_REFERENCE_KDTREE_BUILDER_HPP

#include <cstdint>
#include <vector>

#include "fpgray/hw.h"
#include "fpgray/mesh.hpp"
#include "fpgray/scene.hpp"

namespace fpgtest {

struct ReferenceTree {
    std::vector<fpg_node> nodes;
    std::vector<uint32_t> prim_indices;
    float world_min[3], world_max[3];
    int max_depth = 0;  // the depth limit used
    int depth = 0;      // deepest leaf
};

// The mesh must be valid (compile_scene's checks are not repeated).
ReferenceTree reference_kdtree(const fpgray::Mesh &mesh,
                               const fpgray::BuildOptions &opt = fpgray::BuildOptions());

}  // namespace fpgtest

#endif
