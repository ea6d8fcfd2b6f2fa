// SPDX-License-Identifier: MIT
// TRAV, INTERTRI(B) and INTERS as standalone operations.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "brute_force.hpp"
#include "card_rig.hpp"
#include "rng.hpp"

using namespace fpgtest;

namespace {

template <typename T>
std::vector<fpg_block> blocks_of(const std::vector<T> &units)
{
    std::vector<fpg_block> b(units.size() * sizeof(T) / 16);
    std::memcpy(b.data(), units.data(), units.size() * sizeof(T));
    return b;
}

uint32_t bits(float f)
{
    uint32_t u;
    std::memcpy(&u, &f, 4);
    return u;
}

inIntersectRay ray(float ox, float oy, float oz, float dx, float dy, float dz,
                   float tmax = INFINITY, uint32_t id = 1)
{
    inIntersectRay r{};
    r.rayid = id;
    r.ox = ox, r.oy = oy, r.oz = oz, r.dx = dx, r.dy = dy, r.dz = dz, r.rtmax = tmax;
    return r;
}

TEST(Functions, TravFollowsThePbrtInnerNodeRules)
{
    CardRig rig;
    struct C {
        inIntersectRay r;
        float split;
        uint32_t axis;
        float tmin, tmax;
        uint32_t next, push;
        float ntmin, ntmax;
    } cases[] = {
        // origin below the plane, crossing it inside [tmin, tmax]: below
        // first (index+1), above pushed; range split at tPlane = 2
        {ray(0, 0, 0, 1, 0, 0), 2.f, 0, 0.f, 10.f, 6, 40, 0.f, 2.f},
        // origin above, moving away: only the above child
        {ray(5, 0, 0, 1, 0, 0), 2.f, 0, 0.f, 10.f, 40, 0, 0.f, 10.f},
        // plane beyond tmax: only the first child
        {ray(0, 0, 0, 0, 1, 0), 20.f, 1, 0.f, 10.f, 6, 0, 0.f, 10.f},
        // plane before tmin: only the second child
        {ray(0, 0, 0, 0, 0, 1), 1.f, 2, 3.f, 10.f, 40, 0, 3.f, 10.f},
        // on the plane, direction <= 0: below first
        {ray(0, 0, 2, 0, 0, -1), 2.f, 2, 0.f, 10.f, 6, 0, 0.f, 10.f},
    };
    std::vector<fpg_trav_in> in;
    for (const auto &c : cases) {
        fpg_trav_in u{};
        u.ray = c.r;
        u.node_word0 = bits(c.split);
        u.node_flags = c.axis;
        u.node_word2 = 40;
        u.node_index = 5;
        u.tmin = c.tmin;
        u.tmax = c.tmax;
        in.push_back(u);
    }
    auto out = rig.transfer(FPG_OP_TRAV, uint32_t(in.size()), 0, blocks_of(in), 4, 1);
    for (size_t i = 0; i < out.size(); ++i) {
        fpg_trav_out o;
        std::memcpy(&o, &out[i], 16);
        EXPECT_EQ(o.next_node, cases[i].next) << i;
        EXPECT_EQ(o.push_node, cases[i].push) << i;
        EXPECT_FLOAT_EQ(o.next_tmin, cases[i].ntmin) << i;
        EXPECT_FLOAT_EQ(o.next_tmax, cases[i].ntmax) << i;
    }
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
}

TEST(Functions, IntertriKeepsTheNearerOfCandidateAndCurrent)
{
    CardRig rig;
    Rng rng(3);
    std::vector<fpg_intertri_in> in;
    std::vector<bool> ref_hit;
    std::vector<double> ref_t, ref_u, ref_v;
    std::vector<TestRay> trs;
    for (int i = 0; i < 3000; ++i) {
        fpg_intertri_in u{};
        float p[3][3];
        for (int v = 0; v < 3; ++v) {
            for (int k = 0; k < 3; ++k)
                p[v][k] = rng.uniform() * 2 - 1;
            fpg_vertex vx{p[v][0], p[v][1], p[v][2], 0};
            std::memcpy(&u.v[v], &vx, 16);
        }
        TestRay tr;
        for (int k = 0; k < 3; ++k) {
            tr.o[k] = rng.uniform() * 4 - 2;
            tr.d[k] = rng.uniform() * 2 - 1;
        }
        tr.tmax = (i % 2) ? 1.5f : INFINITY;  // a "current nearest" at 1.5 half the time
        u.ray = ray(tr.o[0], tr.o[1], tr.o[2], tr.d[0], tr.d[1], tr.d[2], tr.tmax, uint32_t(i));
        u.candidate_id = 1000 + uint32_t(i);
        u.current_id = 7;
        u.current_valid = i % 2;
        double t, bu, bv;
        bool h = ray_triangle(tr, p[0], p[1], p[2], &t, &bu, &bv);
        if (std::min({bu, bv, 1 - bu - bv}) > -1e-5 && std::min({bu, bv, 1 - bu - bv}) < 1e-5)
            continue;  // too close to an edge to call
        in.push_back(u);
        ref_hit.push_back(h);
        ref_t.push_back(t);
        ref_u.push_back(bu);
        ref_v.push_back(bv);
        trs.push_back(tr);
    }
    auto out1 = rig.transfer(FPG_OP_INTERTRI, uint32_t(in.size()), 0, blocks_of(in), 6, 1);
    auto out2 = rig.transfer(FPG_OP_INTERTRIB, uint32_t(in.size()), 0, blocks_of(in), 6, 2);
    for (size_t i = 0; i < in.size(); ++i) {
        outIntersectRay o;
        fpg_hit_bary ob;
        std::memcpy(&o, &out1[i], 16);
        std::memcpy(&ob, &out2[2 * i], 32);
        EXPECT_EQ(std::memcmp(&o, &ob.hit, 16), 0);
        EXPECT_EQ(o.rayid, in[i].ray.rayid);
        if (ref_hit[i]) {
            EXPECT_EQ(o.primitiveid, in[i].candidate_id) << i;
            EXPECT_EQ(o.intersected, 1u);
            EXPECT_NEAR(o.rtmax, ref_t[i], 1e-5 * ref_t[i]);
            EXPECT_NEAR(ob.b1, ref_u[i], 1e-5);
            EXPECT_NEAR(ob.b2, ref_v[i], 1e-5);
        } else {
            EXPECT_EQ(o.primitiveid, in[i].current_valid ? 7u : 0u) << i;
            EXPECT_EQ(o.intersected, in[i].current_valid);
            EXPECT_EQ(o.rtmax, in[i].ray.rtmax);
        }
    }
}

TEST(Functions, IntersSphere)
{
    CardRig rig;
    auto unit = [](inIntersectRay r, float cx, float cy, float cz, float rad) {
        fpg_inters_in u{};
        u.ray = r;
        u.cx = cx, u.cy = cy, u.cz = cz, u.radius = rad;
        u.sphere_id = 42;
        return u;
    };
    std::vector<fpg_inters_in> in = {
        unit(ray(0, 0, -5, 0, 0, 1), 0, 0, 0, 1),          // front: t = 4
        unit(ray(0, 0, 0, 0, 0, 1), 0, 0, 0, 1),           // inside: t = 1
        unit(ray(0, 3, -5, 0, 0, 1), 0, 0, 0, 1),          // passes by
        unit(ray(0, 0, 5, 0, 0, 1), 0, 0, 0, 1),           // behind
        unit(ray(0, 0, -5, 0, 0, 1, 3.0f), 0, 0, 0, 1),    // beyond tmax
        unit(ray(10, 10, 10, -1, -1, -1), 0, 0, 0, 2),     // diagonal: |o| - r
        unit(ray(NAN, 0, 0, 0, 0, 1), 0, 0, 0, 1),         // bad ray
    };
    auto out = rig.transfer(FPG_OP_INTERS, uint32_t(in.size()), 0, blocks_of(in), 4, 1);
    const float expect_t[] = {4, 1, -1, -1, -1, float(std::sqrt(300.0) - 2) / float(std::sqrt(3.0)),
                              -1};
    for (size_t i = 0; i < in.size(); ++i) {
        outIntersectRay o;
        std::memcpy(&o, &out[i], 16);
        if (expect_t[i] < 0) {
            EXPECT_EQ(o.intersected, 0u) << i;
            EXPECT_TRUE(o.rtmax == in[i].ray.rtmax || std::isnan(in[i].ray.ox)) << i;
        } else {
            EXPECT_EQ(o.intersected, 1u) << i;
            EXPECT_EQ(o.primitiveid, 42u);
            EXPECT_NEAR(o.rtmax, expect_t[i], 1e-5 * expect_t[i]) << i;
        }
    }
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_INTERS), 1u);
}

}  // namespace
