// SPDX-License-Identifier: MIT
// libFuzzer target: the scene compiler (SAH k-d tree, card-RAM image) on
// arbitrary meshes: NaN and huge coordinates, degenerate and duplicate
// triangles, indices out of range, odd build options.
//   - bad input is refused with fpgray::Error, nothing else escapes;
//   - a compiled tree is well formed: every child and index is in range,
//     its depth fits the card's stack, and every triangle that can be hit
//     appears in a leaf;
//   - the card accepts the image's CHGSCN, and a ray shot at the centroid of
//     any well-shaped triangle along its normal finds a hit no farther than
//     that triangle (the tree lost nothing; brute force is the oracle).
#include <cmath>
#include <vector>

#include "fpgray/error.hpp"
#include "fpgray/scene.hpp"
#include "fpgray_card.h"
#include "fuzz_input.hpp"

using fuzz::Input;

namespace {

float coordinate(Input &in, uint8_t mode)
{
    switch (mode % 3) {
    case 0:
        return float(int8_t(in.u8())) / 4;  // a small grid: duplicates, degenerates
    case 1:
        return in.f32();                     // anything: NaN, inf, huge, tiny
    default:
        return float(int16_t(in.u16())) / 64;
    }
}

// Walk the tree from the root; count where each triangle is referenced.
void check_tree(const fpgray::CompiledScene &cs, size_t ntri, std::vector<int> &seen)
{
    const auto &nodes = cs.nodes();
    const auto &idx = cs.prim_indices();
    struct Item { uint32_t node; int depth; };
    std::vector<Item> todo{{0, 0}};
    size_t visits = 0;

    FUZZ_CHECK(!nodes.empty());
    while (!todo.empty()) {
        Item it = todo.back();
        todo.pop_back();
        FUZZ_CHECK(it.node < nodes.size());
        FUZZ_CHECK(it.depth <= FPG_STACK_DEPTH);
        FUZZ_CHECK(++visits <= nodes.size());  // a tree: each node once
        const fpgray::KdNode &n = nodes[it.node];
        if ((n.flags & 3) == 3) {
            if (n.nprims == 1) {
                FUZZ_CHECK(n.one_primitive < ntri);
                seen[n.one_primitive]++;
            } else {
                for (uint32_t k = 0; k < n.nprims; ++k) {
                    FUZZ_CHECK(size_t(n.primidx_offset) + k < idx.size());
                    FUZZ_CHECK(idx[n.primidx_offset + k] < ntri);
                    seen[idx[n.primidx_offset + k]]++;
                }
            }
            continue;
        }
        FUZZ_CHECK(std::isfinite(n.split));
        FUZZ_CHECK(n.above_child > it.node);
        todo.push_back({it.node + 1, it.depth + 1});
        todo.push_back({n.above_child, it.depth + 1});
    }
}

struct Probe {
    inIntersectRay ray;
    float t;  // the probed triangle's distance
};

// A ray at the centroid of triangle t along its normal, if t is well shaped
// enough that float error cannot make the card miss it.
bool probe(const fpgray::Mesh &m, size_t t, uint32_t id, Probe *p)
{
    double v[3][3];
    for (int k = 0; k < 3; ++k)
        for (int a = 0; a < 3; ++a) {
            v[k][a] = m.vertex(t, k)[a];
            if (!std::isfinite(v[k][a]) || std::fabs(v[k][a]) > 1e4)
                return false;
        }
    double e1[3], e2[3], n[3], c[3];
    for (int a = 0; a < 3; ++a) {
        e1[a] = v[1][a] - v[0][a];
        e2[a] = v[2][a] - v[0][a];
        c[a] = (v[0][a] + v[1][a] + v[2][a]) / 3;
    }
    n[0] = e1[1] * e2[2] - e1[2] * e2[1];
    n[1] = e1[2] * e2[0] - e1[0] * e2[2];
    n[2] = e1[0] * e2[1] - e1[1] * e2[0];
    double area2 = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    double l1 = std::sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    double l2 = std::sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
    double len = std::max(l1, l2);
    if (len < 1e-2 || area2 < 1e-2 * len * len)
        return false;  // tiny or sliver
    const double dist = 1.0;
    p->ray.rayid = id;
    p->ray.ox = float(c[0] + n[0] / area2 * dist);
    p->ray.oy = float(c[1] + n[1] / area2 * dist);
    p->ray.oz = float(c[2] + n[2] / area2 * dist);
    p->ray.dx = float(-n[0] / area2);
    p->ray.dy = float(-n[1] / area2);
    p->ray.dz = float(-n[2] / area2);
    p->ray.rtmax = INFINITY;
    p->t = float(dist);
    return true;
}

// The compiled scene's image and CHGSCN unit in the card's structs (the
// library's RamLine and SceneParams are the same bytes).
std::vector<fpg_block> card_image(const fpgray::CompiledScene &cs, fpg_chgscn *scn)
{
    fpgray::SceneParams p{};
    const std::vector<fpgray::RamLine> lines = cs.image(1, &p);
    std::vector<fpg_block> out(lines.size());
    std::memcpy(out.data(), lines.data(), lines.size() * sizeof(fpg_block));
    std::memcpy(scn, &p, sizeof(*scn));
    return out;
}

// Whether the probe lies in one of the tree's split planes, parallel to it
// (origin on the plane, direction 0 on that axis). There pbrt-v3's
// traversal, which the card follows (thesis 4.3.1), computes the plane's
// distance as 0 * inf = NaN, takes both children with NaN as the bound
// between them, and can stop before a nearer leaf (docs/reliability.md,
// finding 7): a known miss of the specified algorithm, not checked here.
bool in_a_split_plane(const fpgray::CompiledScene &cs, const inIntersectRay &r)
{
    const float o[3] = {r.ox, r.oy, r.oz}, d[3] = {r.dx, r.dy, r.dz};
    for (const fpgray::KdNode &n : cs.nodes())
        if (n.flags < 3 && d[n.flags] == 0 && o[n.flags] == n.split)
            return true;
    return false;
}

void check_on_card(const fpgray::CompiledScene &cs, const fpgray::Mesh &m)
{
    fpg_chgscn scn;
    std::vector<fpg_block> image = card_image(cs, &scn);
    std::vector<Probe> probes;
    // float traversal is only as exact as the scene's extent allows: probe
    // scenes whose every coordinate is moderate (huge ones are fuzzed for
    // crashes and the tree's form, not for the hits)
    bool moderate = true;
    for (float x : m.positions)
        moderate &= std::fabs(x) <= 1e4f;
    for (size_t t = 0; moderate && t < m.triangle_count() && probes.size() < 16; ++t) {
        Probe p;
        if (probe(m, t, uint32_t(probes.size()), &p))
            probes.push_back(p);
    }
    fpg_card_config cfg;
    fpg_card_config_default(&cfg);
    cfg.ram_lines = image.size() + 2;
    cfg.outbuf_blocks = 64;
    fpg_card *c = fpg_card_new(&cfg, 0);
    FUZZ_CHECK(c);
    std::vector<fpg_block> in;
    fpg_block b{};
    b.w[0] = FPG_CMD(FPG_OP_LOAD, uint32_t(image.size() + 1));
    in.push_back(b);
    in.push_back(fpg_block{});  // into line 1
    in.insert(in.end(), image.begin(), image.end());
    b.w[0] = FPG_CMD(FPG_OP_CHGSCN, 1);
    in.push_back(b);
    fpg_block u[4];
    std::memcpy(u, &scn, sizeof(scn));
    in.insert(in.end(), u, u + 4);
    FUZZ_CHECK(fpg_card_write(c, in.data(), in.size()) == in.size());
    FUZZ_CHECK(fpg_card_read_register(c, FPG_REG_ERROR) == 0);
    FUZZ_CHECK(fpg_card_read_register(c, FPG_REG_SCENES) & 1);
    if (!probes.empty()) {
        in.clear();
        b.w[0] = FPG_CMD(FPG_OP_KDINT, uint32_t(probes.size()));
        in.push_back(b);
        for (const Probe &p : probes) {
            fpg_block two[2];
            std::memcpy(two, &p.ray, sizeof(p.ray));
            in.insert(in.end(), two, two + 2);
        }
        FUZZ_CHECK(fpg_card_write(c, in.data(), in.size()) == in.size());
        std::vector<outIntersectRay> out(probes.size());
        FUZZ_CHECK(fpg_card_read(c, reinterpret_cast<fpg_block *>(out.data()), out.size()) ==
                   out.size());
        for (size_t i = 0; i < probes.size(); ++i) {
            FUZZ_CHECK(out[i].rayid == i);
            FUZZ_CHECK(out[i].primitiveid < FPG_PRIM_ERROR);
            if (in_a_split_plane(cs, probes[i].ray))
                continue;
            FUZZ_CHECK(out[i].intersected == 1);
            FUZZ_CHECK(out[i].rtmax <= probes[i].t * (1 + 1e-3f) + 1e-4f);
        }
    }
    fpg_card_free(c);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    Input in(data, size);
    fpgray::Mesh m;
    fpgray::BuildOptions opt;
    const uint8_t mode = in.u8();
    const size_t nv = 1 + in.u8();
    const size_t ntri = in.u8();

    if (mode & 0x10)
        opt.max_prims = 1 + (in.u8() & 7);
    if (mode & 0x20)
        opt.max_depth = int(in.u8() % 100) - 5;
    if (mode & 0x40)
        opt.empty_bonus = float(in.u8()) / 255;
    // coordinates all in one encoding, or (3) each with its own
    for (size_t i = 0; i < 3 * nv; ++i) {
        uint8_t how = (mode >> 2) & 3;
        m.positions.push_back(coordinate(in, how == 3 ? in.u8() : how));
    }
    for (size_t i = 0; i < 3 * ntri; ++i) {
        uint8_t x = in.u8();
        // mostly valid indices; a few point past the vertices
        m.indices.push_back((mode & 0x80) ? x : uint32_t(x % nv));
    }
    if ((mode & 3) == 3 && !m.indices.empty())
        m.indices.pop_back();  // a count that is not a multiple of 3

    fpgray::CompiledScene cs;
    try {
        cs = fpgray::compile_scene(m, opt);
    } catch (const fpgray::Error &) {
        return 0;  // refused with a reason: fine
    }
    // accepted: the mesh was well formed
    FUZZ_CHECK(m.indices.size() % 3 == 0 && !m.indices.empty());
    for (uint32_t i : m.indices)
        FUZZ_CHECK(i < m.vertex_count());
    std::vector<int> seen(m.triangle_count());
    check_tree(cs, m.triangle_count(), seen);
    for (size_t t = 0; t < seen.size(); ++t) {
        Probe p;
        if (probe(m, t, 0, &p))
            FUZZ_CHECK(seen[t] > 0);  // every hittable triangle is somewhere
    }
    check_on_card(cs, m);
    return 0;
}
