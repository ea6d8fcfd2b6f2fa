// SPDX-License-Identifier: MIT
// libFuzzer target: kdintersect on an arbitrary card RAM image, scene slot
// and rays. RAM is allocated to its exact size (ASan sees any access
// outside it). For every ray:
//   - the result is a pure function of its inputs: the same call again
//     gives the same bits;
//   - the error codes follow the data sheet (section 6.4): non-finite
//     origin or direction, or NaN rtmax, is BAD_RAY; a zero direction is
//     ZERO_DIR; a failed ray is a miss that keeps rtmax;
//   - a hit lies on its ray within (0, rtmax], names a triangle that is in
//     RAM, has barycentrics in the triangle, and the point they give is the
//     point o + t d (for coordinates where float error is bounded);
//   - a nearest hit implies an any-hit (KdOCC visits the same nodes in the
//     same order without pruning);
//   - when CHGSCN accepts the slot, the whole card (LOAD, CHGSCN, KdINT,
//     on two threads, completing in shuffled order) gives the same bits.
#include <cmath>
#include <vector>

#include "fpgray_card.h"
#include "fuzz_input.hpp"

using fuzz::Input;
#include "kdintersect.h"

namespace {

bool finite3(float a, float b, float c)
{
    return std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
}

bool same_result(const fpg_kd_result &a, const fpg_kd_result &b)
{
    return a.hit == b.hit && std::memcmp(&a.t, &b.t, 4) == 0 && a.prim == b.prim &&
           std::memcmp(&a.b1, &b.b1, 4) == 0 && std::memcmp(&a.b2, &b.b2, 4) == 0 &&
           a.error == b.error && a.steps == b.steps;
}

void check_hit(const fpg_ram &ram, const fpg_scene &sc, const inIntersectRay &ray,
               const fpg_kd_result &r)
{
    float p[3][3];
    FUZZ_CHECK(r.t > 0 && r.t <= ray.rtmax * (1 + 1e-6f));  // pbrt: scaled bound
    for (int k = 0; k < 3; ++k)
        FUZZ_CHECK(fpg_ram_vertex(&ram, uint64_t(sc.prim_base) + 3ull * r.prim + k, p[k]));
    FUZZ_CHECK(r.b1 >= 0 && r.b2 >= 0 && r.b1 + r.b2 <= 1 + 1e-5f);
    double scale = 0;
    for (auto &v : p)
        for (float x : v)
            scale = std::max(scale, std::fabs(double(x)));
    const float o[3] = {ray.ox, ray.oy, ray.oz}, d[3] = {ray.dx, ray.dy, ray.dz};
    for (int k = 0; k < 3; ++k) {
        scale = std::max(scale, std::fabs(double(o[k])));
        scale = std::max(scale, std::fabs(double(d[k]) * r.t));
    }
    if (scale > 1e6 || scale < 1e-6)
        return;  // float error not bounded well enough to compare points
    for (int k = 0; k < 3; ++k) {
        double at = double(o[k]) + double(r.t) * double(d[k]);
        double bary = (1.0 - r.b1 - r.b2) * p[0][k] + double(r.b1) * p[1][k] +
                      double(r.b2) * p[2][k];
        FUZZ_CHECK(std::fabs(at - bary) <= 1e-3 * scale);
    }
}

// The same rays through the whole card; false if CHGSCN rejects the slot.
void through_card(const std::vector<fpg_block> &lines, const fpg_chgscn &scn,
                  const std::vector<inIntersectRay> &rays,
                  const std::vector<fpg_kd_result> &direct, uint32_t seed)
{
    fpg_card_config cfg;
    fpg_card_config_default(&cfg);
    cfg.ram_lines = lines.size();
    cfg.outbuf_blocks = 64;
    cfg.threads = 2;
    fpg_card *c = fpg_card_new(&cfg, 0);
    FUZZ_CHECK(c);
    std::vector<fpg_block> in;
    fpg_block b{};
    if (lines.size() > 1) {
        b.w[0] = FPG_CMD(FPG_OP_LOAD, uint32_t(lines.size()));  // header + lines 1..
        in.push_back(b);
        in.push_back(fpg_block{});  // header: line 1 minus one
        in.insert(in.end(), lines.begin() + 1, lines.end());
    }
    b = fpg_block{};
    b.w[0] = FPG_CMD(FPG_OP_CHGSCN, 1);
    in.push_back(b);
    fpg_block u[4];
    std::memcpy(u, &scn, sizeof(scn));
    in.insert(in.end(), u, u + 4);
    FUZZ_CHECK(fpg_card_write(c, in.data(), in.size()) == in.size());
    if (fpg_card_read_register(c, FPG_REG_SCENES) != (1u << scn.slot)) {
        fpg_card_free(c);
        return;
    }
    in.clear();
    b = fpg_block{};
    b.w[0] = FPG_CMD(FPG_OP_KDINT, uint32_t(rays.size()));
    in.push_back(b);
    for (const inIntersectRay &r : rays) {
        fpg_block two[2];
        std::memcpy(two, &r, sizeof(r));
        in.insert(in.end(), two, two + 2);
    }
    fpg_card_set_completion(c, FPG_COMPLETE_SHUFFLED, seed, 1);
    FUZZ_CHECK(fpg_card_write(c, in.data(), in.size()) == in.size());
    while (fpg_card_in_flight(c))
        fpg_card_complete(c, 1 + seed++ % 3);
    fpg_card_set_completion(c, FPG_COMPLETE_IN_ORDER, 0, 0);
    std::vector<outIntersectRay> out(rays.size());
    FUZZ_CHECK(fpg_card_read(c, reinterpret_cast<fpg_block *>(out.data()), out.size()) ==
               out.size());
    for (size_t i = 0; i < rays.size(); ++i) {
        const fpg_kd_result &r = direct[i];
        FUZZ_CHECK(out[i].rayid == rays[i].rayid);
        FUZZ_CHECK(out[i].intersected == (r.hit ? 1u : 0u));
        FUZZ_CHECK(out[i].primitiveid ==
                   (r.error ? (FPG_PRIM_ERROR | r.error) : r.hit ? r.prim : 0u));
        float t = r.hit ? r.t : rays[i].rtmax;
        FUZZ_CHECK(std::memcmp(&out[i].rtmax, &t, 4) == 0);
    }
    fpg_card_free(c);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    Input in(data, size);
    const size_t nlines = 2 + in.u16() % 4096;
    std::vector<fpg_block> lines(nlines);
    fpg_chgscn scn;

    in.bytes(&scn, sizeof(scn));
    scn.slot %= FPG_SCENE_SLOTS;
    const uint8_t fix = in.u8();
    if (fix & 1) {  // mostly in range, so the traversal gets somewhere
        scn.node_base %= nlines;
        scn.prim_base %= nlines;
        scn.primidx_base %= nlines;
    }
    if (fix & 2) {
        scn.flags = FPG_SCN_VALID;
        scn.rsvd = 0;
        scn.root_flags &= 3;
    }
    const size_t nrays = 1 + (in.u8() & 3);
    std::vector<inIntersectRay> rays(nrays);
    for (inIntersectRay &r : rays)
        in.bytes(&r, sizeof(r));
    for (size_t i = 1; i < nlines; ++i)  // line 0 is the null pointer
        in.bytes(&lines[i], 16);

    fpg_scene sc{};
    fpg_scene_from_chgscn(&sc, &scn);
    const fpg_ram ram = {lines.data(), nlines};

    std::vector<fpg_kd_result> nearest(nrays);
    for (size_t i = 0; i < nrays; ++i) {
        const inIntersectRay &ray = rays[i];
        fpg_kd_result r1, r2, any;
        fpg_kd_intersect(&ram, &sc, &ray, FPG_KD_NEAREST, &r1);
        fpg_kd_intersect(&ram, &sc, &ray, FPG_KD_NEAREST, &r2);
        fpg_kd_intersect(&ram, &sc, &ray, FPG_KD_ANY, &any);
        FUZZ_CHECK(same_result(r1, r2));
        nearest[i] = r1;
        const bool finite = finite3(ray.ox, ray.oy, ray.oz) && finite3(ray.dx, ray.dy, ray.dz) &&
                            !std::isnan(ray.rtmax);
        if (!finite)
            FUZZ_CHECK(r1.error == FPG_RAYERR_BAD_RAY && any.error == FPG_RAYERR_BAD_RAY);
        else if (ray.dx == 0 && ray.dy == 0 && ray.dz == 0)
            FUZZ_CHECK(r1.error == FPG_RAYERR_ZERO_DIR);
        if (r1.error || !r1.hit) {
            FUZZ_CHECK(!r1.hit);
            FUZZ_CHECK(std::memcmp(&r1.t, &ray.rtmax, 4) == 0);
        }
        if (r1.error)
            continue;
        if (r1.hit) {
            check_hit(ram, sc, ray, r1);
            FUZZ_CHECK(any.hit && !any.error);
        }
        if (any.hit)
            check_hit(ram, sc, ray, any);
    }
    through_card(lines, scn, rays, nearest, in.u32());
    return 0;
}
