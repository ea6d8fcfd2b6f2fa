// SPDX-License-Identifier: MIT
// pbrt-dump-check: replay a pbrt-fpgray dump (docs/pbrt.md) on the card and
// compare with pbrt's own k-d tree result bit for bit: hit or miss, the
// primitive, t, b1, b2 for intersect rays; occluded or not for occlusion
// rays. With --exact (the dump of pbrt-card, whose triangle test is the
// card's) any difference fails; without it (stock pbrt) differences are
// counted by kind, and each must be explained by the one known cause: pbrt's
// float edge functions against the card's double ones.
#include <algorithm>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "cli.hpp"
#include "dump_io.hpp"
#include "fpgray/fpgray.hpp"
#include "fpgray/scene.hpp"

using namespace fpgex;

namespace {

const char kUsage[] =
    "usage: pbrt-dump-check --dump DIR [--exact] [--device NAME] [--batch N] [--show N]\n"
    "Replay DIR/intersect.rays and DIR/occlusion.rays of a pbrt-fpgray dump on\n"
    "the card against DIR/mesh.bin and compare with pbrt's results to the bit.\n\n"
    "  --dump DIR     the dump (mesh.bin, intersect.rays, occlusion.rays, and\n"
    "                 kdtree.bin: pbrt's tree, compared node for node with the\n"
    "                 scene compiler's)\n"
    "  --exact        fail on any difference (dumps of pbrt-card)\n"
    "  --device NAME  emu (default), /dev/fpgray0, ...\n"
    "  --batch N      rays per library call: 1 is Accelerator \"fpgray\"'s one-ray\n"
    "                 mode, 256 a tile of its batched mode (default: all rays of\n"
    "                 a file in one call)\n"
    "  --show N       print the first N differing rays that the float/double\n"
    "                 edge functions do not explain (default 5)\n"
    "Prints one summary line per ray file; exit 1 on a failed check (--exact:\n"
    "any difference; otherwise one not explained by float vs double edge\n"
    "functions), 2 on bad input.\n";

uint32_t bits(float f)
{
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}

// The rays in calls of `batch` rays each (0: one call), as an accelerator
// in that mode would ask: the answers may not depend on it.
void trace(fpgray::Device &dev, const fpgray::Scene &scene, const std::vector<fpgray::Ray> &rays,
           fpgray::Hit *hits, uint8_t *occ, size_t batch)
{
    const size_t step = batch ? batch : std::max<size_t>(rays.size(), 1);
    for (size_t at = 0; at < rays.size(); at += step) {
        const size_t n = std::min(step, rays.size() - at);
        if (hits)
            dev.intersect(scene, rays.data() + at, hits + at, n);
        else
            dev.occluded(scene, rays.data() + at, occ + at, n);
    }
}

fpgray::Ray ray_of(const DumpRecord &r)
{
    return fpgray::Ray{{r.org[0], r.org[1], r.org[2]}, {r.dir[0], r.dir[1], r.dir[2]}, r.tfar};
}

// pbrt-v3's watertight test (shared/design/pbrt-v3-algorithms.md) up to the
// delta-t check, in pbrt's arithmetic (e0..e2 in float, double only when one
// is 0) or the card's (always double). Used to explain a difference: the
// reference must be what the float test gives, the card's answer what the
// double test gives.
struct TriHit {
    bool hit = false;
    float t = 0, b1 = 0, b2 = 0;
};

TriHit watertight(const fpgray::Mesh &m, uint32_t prim, const DumpRecord &r, bool card)
{
    TriHit out;
    float p[3][3];
    for (int k = 0; k < 3; ++k)
        for (int c = 0; c < 3; ++c)
            p[k][c] = m.vertex(prim, k)[c] - r.org[c];
    const float ad[3] = {std::fabs(r.dir[0]), std::fabs(r.dir[1]), std::fabs(r.dir[2])};
    const int kz = ad[0] > ad[1] ? (ad[0] > ad[2] ? 0 : 2) : (ad[1] > ad[2] ? 1 : 2);
    const int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
    const float dx = r.dir[kx], dy = r.dir[ky], dz = r.dir[kz];
    float x[3], y[3], z[3];
    for (int k = 0; k < 3; ++k) {
        x[k] = p[k][kx];
        y[k] = p[k][ky];
        z[k] = p[k][kz];
    }
    const float sx = -dx / dz, sy = -dy / dz, sz = 1.f / dz;
    for (int k = 0; k < 3; ++k) {
        x[k] += sx * z[k];
        y[k] += sy * z[k];
    }
    float e0 = x[1] * y[2] - y[1] * x[2];
    float e1 = x[2] * y[0] - y[2] * x[0];
    float e2 = x[0] * y[1] - y[0] * x[1];
    if (card || e0 == 0 || e1 == 0 || e2 == 0) {
        e0 = float(double(y[2]) * double(x[1]) - double(x[2]) * double(y[1]));
        e1 = float(double(y[0]) * double(x[2]) - double(x[0]) * double(y[2]));
        e2 = float(double(y[1]) * double(x[0]) - double(x[1]) * double(y[0]));
    }
    if ((e0 < 0 || e1 < 0 || e2 < 0) && (e0 > 0 || e1 > 0 || e2 > 0))
        return out;
    const float det = e0 + e1 + e2;
    if (det == 0)
        return out;
    for (int k = 0; k < 3; ++k)
        z[k] *= sz;
    const float ts = e0 * z[0] + e1 * z[1] + e2 * z[2];
    if (det < 0 && (ts >= 0 || ts < r.tfar * det))
        return out;
    if (det > 0 && (ts <= 0 || ts > r.tfar * det))
        return out;
    const float inv = 1 / det;
    out.hit = true;  // (the delta-t check only rejects; it is not needed here)
    out.t = ts * inv;
    out.b1 = e1 * inv;
    out.b2 = e2 * inv;
    return out;
}

bool same(const TriHit &h, float t, float b1, float b2)
{
    return h.hit && bits(h.t) == bits(t) && bits(h.b1) == bits(b1) && bits(h.b2) == bits(b2);
}

// The kinds of difference, in the order a ray is classified.
struct Counts {
    size_t rays = 0, hits = 0, errors = 0;
    size_t hit_miss = 0;  // one hits, the other misses
    size_t prim = 0;      // both hit, different triangles
    size_t t = 0;         // same triangle, t differs in its bits
    size_t bary = 0;      // same triangle and t, b1 or b2 differ
    size_t max_t_ulps = 0;
    size_t explained = 0;  // float test gives pbrt's answer, double the card's
    size_t differing() const { return hit_miss + prim + t + bary; }
};

void show(const char *what, size_t i, const DumpRecord &r, const fpgray::Hit &h)
{
    std::printf("  ray %zu %s: o=(%a,%a,%a) d=(%a,%a,%a) tmax=%a\n"
                "    pbrt: prim %" PRIu32 " t=%a (%.9g) b1=%a b2=%a\n"
                "    card: prim %" PRIu32 " t=%a (%.9g) b1=%a b2=%a error %" PRIu32 "\n",
                i, what, r.org[0], r.org[1], r.org[2], r.dir[0], r.dir[1], r.dir[2], r.tfar,
                r.prim, r.t, r.t, r.u, r.v, h.prim_id, h.t, h.t, h.u, h.v, h.error);
}

Counts check_intersect(fpgray::Device &dev, const fpgray::Scene &scene, const RayFile &f,
                       const fpgray::Mesh &mesh, size_t batch, size_t nshow)
{
    std::vector<fpgray::Ray> rays;
    rays.reserve(f.records.size());
    for (const auto &r : f.records)
        rays.push_back(ray_of(r));
    std::vector<fpgray::Hit> hits(rays.size());
    trace(dev, scene, rays, hits.data(), nullptr, batch);
    Counts c;
    c.rays = rays.size();
    size_t shown = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        const DumpRecord &r = f.records[i];
        const fpgray::Hit &h = hits[i];
        const bool ref_hit = r.prim != fpgray::kInvalidId;
        c.hits += ref_hit;
        c.errors += h.error != 0;
        const char *what = nullptr;
        if (ref_hit != h.hit()) {
            ++c.hit_miss;
            what = "hit/miss";
        } else if (!ref_hit) {
            continue;
        } else if (r.prim != h.prim_id) {
            ++c.prim;
            what = "primitive";
        } else if (bits(r.t) != bits(h.t)) {
            ++c.t;
            what = "t";
            const int64_t d = int64_t(bits(r.t)) - int64_t(bits(h.t));
            c.max_t_ulps = std::max<size_t>(c.max_t_ulps, size_t(d < 0 ? -d : d));
        } else if (bits(r.u) != bits(h.u) || bits(r.v) != bits(h.v)) {
            ++c.bary;
            what = "barycentrics";
        }
        if (!what)
            continue;
        // explained if pbrt's float test reproduces pbrt's answer and the
        // card's double test the card's (for the triangles each names)
        const bool ref_ok = !ref_hit || same(watertight(mesh, r.prim, r, false), r.t, r.u, r.v);
        const bool card_ok = !h.hit() || same(watertight(mesh, h.prim_id, r, true), h.t, h.u, h.v);
        if (ref_ok && card_ok) {
            ++c.explained;
        } else if (shown++ < nshow) {
            show(what, i, r, h);
        }
    }
    return c;
}

// occlusion.rays: primID 0 = occluded, 0xffffffff = not (docs/pbrt.md)
Counts check_occlusion(fpgray::Device &dev, const fpgray::Scene &scene, const RayFile &f,
                       size_t batch, size_t nshow)
{
    std::vector<fpgray::Ray> rays;
    for (const auto &r : f.records)
        rays.push_back(ray_of(r));
    std::vector<uint8_t> occ(rays.size());
    Counts c0;
    if (rays.empty())
        return c0;
    trace(dev, scene, rays, nullptr, occ.data(), batch);
    Counts c;
    c.rays = rays.size();
    size_t shown = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        const bool ref = f.records[i].prim != fpgray::kInvalidId;
        c.hits += ref;
        if (ref != (occ[i] != 0)) {
            ++c.hit_miss;
            if (shown++ < nshow)
                std::printf("  occlusion ray %zu: pbrt %d, card %d\n", i, int(ref), int(occ[i]));
        }
    }
    return c;
}

// DIR/kdtree.bin (pbrt's KdTreeAccel as built) against the card's scene
// compiler on the same mesh, node for node. Returns the differences found
// (0: identical); -1 if the dump has no tree.
long compare_tree(const std::string &path, const fpgray::Mesh &mesh)
{
    std::FILE *f = std::fopen(path.c_str(), "rb");
    if (!f)
        return -1;
    char magic[8];
    uint32_t head[2];
    std::vector<uint32_t> nodes, idx;
    bool ok = std::fread(magic, 8, 1, f) == 1 && std::memcmp(magic, "PBRTKD1", 8) == 0 &&
              std::fread(head, sizeof(head), 1, f) == 1;
    if (ok) {
        nodes.resize(2 * size_t(head[0]));
        idx.resize(head[1]);
        ok = std::fread(nodes.data(), 4, nodes.size(), f) == nodes.size() &&
             std::fread(idx.data(), 4, idx.size(), f) == idx.size();
    }
    std::fclose(f);
    if (!ok)
        throw std::runtime_error(path + ": not a complete PBRTKD1 file");
    const fpgray::CompiledScene cs = fpgray::compile_scene(mesh);
    const auto &cn = cs.nodes();
    const auto &ci = cs.prim_indices();
    long diffs = 0;
    if (cn.size() != head[0] || ci.size() != idx.size()) {
        std::printf("  tree: pbrt %u nodes, %u indices; scene compiler %zu nodes, %zu indices\n",
                    head[0], head[1], cn.size(), ci.size());
        ++diffs;
    }
    const size_t n = std::min<size_t>(cn.size(), head[0]);
    for (size_t i = 0; i < n; ++i) {
        const uint32_t w0 = nodes[2 * i], w1 = nodes[2 * i + 1];
        if (cn[i].word0 != w0 || cn[i].flags != (w1 & 3u) || cn[i].word2 != (w1 >> 2)) {
            if (diffs++ < 5)
                std::printf("  tree node %zu: pbrt (0x%08x, flags %u, %u), compiler (0x%08x, "
                            "flags %u, %u)\n", i, w0, w1 & 3u, w1 >> 2, cn[i].word0,
                            cn[i].flags, cn[i].word2);
        }
    }
    for (size_t i = 0; i < std::min(ci.size(), idx.size()); ++i)
        if (ci[i] != idx[i] && diffs++ < 5)
            std::printf("  primitive index %zu: pbrt %u, compiler %u\n", i, idx[i], ci[i]);
    std::printf("tree %s: pbrt %u nodes, %u primitive indices; scene compiler %s\n",
                path.c_str(), head[0], head[1], diffs ? "DIFFERS" : "identical, node for node");
    return diffs;
}

}  // namespace

int main(int argc, char **argv)
{
    Cli cli(argc, argv, "pbrt-dump-check", kUsage, 2);
    std::string dir, device = "emu";
    bool exact = false;
    size_t nshow = 5, batch = 0;
    while (cli.next()) {
        if (cli.is("--dump"))
            dir = cli.value();
        else if (cli.is("--exact"))
            exact = true;
        else if (cli.is("--device"))
            device = cli.value();
        else if (cli.is("--batch")) {
            char *end = nullptr;
            const char *v = cli.value();
            batch = size_t(std::strtoul(v, &end, 10));
            if (!*v || *end || batch == 0)
                cli.die(std::string("--batch needs a number of rays >= 1, not '") + v + "'");
        } else if (cli.is("--show"))
            nshow = size_t(std::strtoul(cli.value(), nullptr, 10));
        else
            cli.unknown();
    }
    if (dir.empty())
        cli.die("--dump DIR is required (see --help)");
    bool ok = true;
    try {
        const RayFile isect = read_rays(dir + "/intersect.rays");
        const RayFile occl = read_rays(dir + "/occlusion.rays");
        if (!(isect.flags & 1) || !(occl.flags & 2))
            cli.die(dir + ": the ray files carry no pbrt reference (flags)");
        fpgray::Device dev(device);
        const fpgray::Mesh mesh = fpgray::load_mesh(dir + "/mesh.bin");
        const fpgray::Scene scene = dev.upload(mesh);
        // the tree does not depend on the triangle test: identical for both
        const long tree_diffs = compare_tree(dir + "/kdtree.bin", mesh);
        const Counts ci = check_intersect(dev, scene, isect, mesh, batch, nshow);
        if (batch)
            std::printf("library calls of %zu rays each\n", batch);
        std::printf("intersect %s: %zu rays, %zu hits; differ: %zu (hit/miss %zu, primitive "
                    "%zu, t %zu (max %zu ulps), barycentrics %zu), of them explained by float "
                    "vs double edge functions %zu; card errors %zu\n",
                    dir.c_str(), ci.rays, ci.hits, ci.differing(), ci.hit_miss, ci.prim, ci.t,
                    ci.max_t_ulps, ci.bary, ci.explained, ci.errors);
        const Counts co = check_occlusion(dev, scene, occl, batch, nshow);
        std::printf("occlusion %s: %zu rays, %zu occluded; differ: %zu\n", dir.c_str(), co.rays,
                    co.hits, co.hit_miss);
        // BDPT traces its visibility with Intersect (Tr), so an empty
        // occlusion file is normal there; no intersect ray at all is not
        if (ci.rays == 0)
            cli.die(dir + ": intersect.rays is empty");
        // --exact: nothing may differ; otherwise every difference must be
        // one that the float/double edge functions explain
        ok = ci.errors == 0 && co.differing() == 0 && tree_diffs <= 0 &&
             (exact ? ci.differing() == 0 : ci.differing() == ci.explained);
    } catch (const std::exception &e) {
        cli.die(e.what());
    }
    if (!ok)
        std::printf("pbrt-dump-check: FAILED: %s\n",
                    exact ? "the card is not bit-exact with pbrt-card"
                          : "differences that float vs double edge functions do not explain");
    return ok ? 0 : 1;
}
