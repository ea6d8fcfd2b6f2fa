// SPDX-License-Identifier: MIT
#include "median_tree.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <functional>
#include <limits>

namespace fpgtest {

CardImage build_median_image(const fpgray::Mesh &mesh, unsigned max_leaf, unsigned max_depth,
                             uint32_t first_line)
{
    const size_t n = mesh.triangle_count();
    std::vector<std::array<float, 6>> pb(n);
    for (size_t p = 0; p < n; ++p) {
        auto &b = pb[p];
        for (int k = 0; k < 3; ++k) {
            b[size_t(k)] = std::numeric_limits<float>::infinity();
            b[size_t(k) + 3] = -b[size_t(k)];
        }
        for (int v = 0; v < 3; ++v)
            for (int k = 0; k < 3; ++k) {
                b[size_t(k)] = std::min(b[size_t(k)], mesh.vertex(p, v)[k]);
                b[size_t(k) + 3] = std::max(b[size_t(k) + 3], mesh.vertex(p, v)[k]);
            }
    }
    std::array<float, 6> world;
    for (int k = 0; k < 3; ++k) {
        world[size_t(k)] = std::numeric_limits<float>::infinity();
        world[size_t(k) + 3] = -world[size_t(k)];
    }
    for (const auto &b : pb)
        for (int k = 0; k < 3; ++k) {
            world[size_t(k)] = std::min(world[size_t(k)], b[size_t(k)]);
            world[size_t(k) + 3] = std::max(world[size_t(k) + 3], b[size_t(k) + 3]);
        }

    CardImage img;
    std::vector<fpg_node> nodes;
    std::vector<uint32_t> idx;
    std::function<void(std::array<float, 6>, std::vector<uint32_t> &, unsigned)> build =
        [&](std::array<float, 6> box, std::vector<uint32_t> &prims, unsigned depth) {
            const size_t me = nodes.size();
            nodes.push_back(fpg_node{});
            int axis = 0;
            float ext[3];
            for (int k = 0; k < 3; ++k)
                ext[k] = box[size_t(k) + 3] - box[size_t(k)];
            if (ext[1] > ext[axis])
                axis = 1;
            if (ext[2] > ext[axis])
                axis = 2;
            const float split = 0.5f * (box[size_t(axis)] + box[size_t(axis) + 3]);
            std::vector<uint32_t> below, above;
            if (prims.size() > max_leaf && depth < max_depth) {
                for (uint32_t p : prims) {
                    if (pb[p][size_t(axis)] < split)
                        below.push_back(p);
                    if (pb[p][size_t(axis) + 3] > split)
                        above.push_back(p);
                    if (pb[p][size_t(axis)] == split && pb[p][size_t(axis) + 3] == split)
                        below.push_back(p);
                }
            }
            // a split that leaves one side empty still cuts space (it makes
            // an empty leaf); only one that separates nothing is useless
            const bool leaf = prims.size() <= max_leaf || depth >= max_depth ||
                              (below.size() == prims.size() && above.size() == prims.size());
            if (leaf) {
                fpg_node &nd = nodes[me];
                nd.flags = FPG_NODE_LEAF;
                nd.nprims = uint32_t(prims.size());
                img.leaves++;
                if (prims.empty()) {
                    nd.word0 = 0;
                    img.empty_leaves++;
                } else if (prims.size() == 1) {
                    nd.one_primitive = prims[0];
                } else {
                    nd.primidx_offset = uint32_t(idx.size());
                    idx.insert(idx.end(), prims.begin(), prims.end());
                    img.multi_leaves++;
                }
                return;
            }
            prims.clear();
            prims.shrink_to_fit();
            auto bbox = box, abox = box;
            bbox[size_t(axis) + 3] = split;
            abox[size_t(axis)] = split;
            build(bbox, below, depth + 1);
            const uint32_t above_index = uint32_t(nodes.size());
            build(abox, above, depth + 1);
            fpg_node &nd = nodes[me];
            nd.split = split;
            nd.flags = uint32_t(axis);
            nd.above_child = above_index;
        };
    std::vector<uint32_t> all(n);
    for (size_t i = 0; i < n; ++i)
        all[i] = uint32_t(i);
    build(world, all, 0);
    img.nodes = nodes.size();

    img.first_line = first_line;
    const uint32_t prim_base = first_line;
    const uint32_t node_base = prim_base + uint32_t(3 * n);
    const uint32_t idx_base = node_base + uint32_t(nodes.size());
    img.lines.resize(3 * n + nodes.size() + (idx.size() + 3) / 4);
    std::memset(img.lines.data(), 0, img.lines.size() * sizeof(fpg_block));
    for (size_t p = 0; p < n; ++p)
        for (int v = 0; v < 3; ++v) {
            fpg_vertex vx{};
            vx.x = mesh.vertex(p, v)[0];
            vx.y = mesh.vertex(p, v)[1];
            vx.z = mesh.vertex(p, v)[2];
            std::memcpy(&img.lines[3 * p + size_t(v)], &vx, 16);
        }
    std::memcpy(&img.lines[3 * n], nodes.data(), nodes.size() * 16);
    for (size_t i = 0; i < idx.size(); ++i)
        img.lines[3 * n + nodes.size() + i / 4].w[i % 4] = idx[i];

    fpg_chgscn &s = img.scn;
    std::memset(&s, 0, sizeof(s));
    for (int k = 0; k < 3; ++k) {
        s.world_min[k] = world[size_t(k)];
        s.world_max[k] = world[size_t(k) + 3];
    }
    s.slot = 0;
    s.flags = FPG_SCN_VALID;
    s.root_node = 0;
    s.root_word0 = nodes[0].word0;
    s.root_flags = nodes[0].flags;
    s.root_word2 = nodes[0].word2;
    s.node_base = node_base;
    s.prim_base = prim_base;
    s.primidx_base = idx_base;
    return img;
}

}  // namespace fpgtest
