// SPDX-License-Identifier: MIT
// A deliberately simple k-d tree (spatial median of the longest axis,
// straddling triangles on both sides) written straight into the card-RAM
// layout of hw.h. Test-only: it lets the card model be checked without the
// library's SAH builder, and it makes empty, one-primitive and
// multi-primitive leaves.
#ifndef FPGRAY_TEST_MEDIAN_TREE_HPP
#define FPGRAY_TEST_MEDIAN_TREE_HPP

#include <cstdint>
#include <vector>

#include "fpgray/hw.h"
#include "fpgray/mesh.hpp"

namespace fpgtest {

struct CardImage {
    uint32_t first_line = 1;          // RAM line of lines[0]
    std::vector<fpg_block> lines;     // triangles, nodes, primitive indices
    fpg_chgscn scn{};                 // parameters for CHGSCN (slot 0)
    size_t nodes = 0, leaves = 0, empty_leaves = 0, multi_leaves = 0;
};

CardImage build_median_image(const fpgray::Mesh &mesh, unsigned max_leaf = 3,
                             unsigned max_depth = 22, uint32_t first_line = 1);

}  // namespace fpgtest

#endif
