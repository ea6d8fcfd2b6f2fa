// SPDX-License-Identifier: MIT
// Anything the host sends is safe: broken scene data, bad rays, bad
// commands. The model reports the problem per ray and in the error
// registers, never reads or writes outside its RAM, never loops forever.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "card_rig.hpp"
#include "median_tree.hpp"
#include "rng.hpp"

using namespace fpgtest;

namespace {

inIntersectRay ray(float ox, float oy, float oz, float dx, float dy, float dz,
                   float tmax = INFINITY, uint32_t id = 1)
{
    inIntersectRay r{};
    r.rayid = id;
    r.ox = ox, r.oy = oy, r.oz = oz, r.dx = dx, r.dy = dy, r.dz = dz, r.rtmax = tmax;
    return r;
}

fpg_node interior(uint32_t axis, float split, uint32_t above)
{
    fpg_node n{};
    n.split = split;
    n.flags = axis;
    n.above_child = above;
    return n;
}

fpg_node leaf(uint32_t nprims, uint32_t word0)
{
    fpg_node n{};
    n.flags = FPG_NODE_LEAF;
    n.nprims = nprims;
    n.word0 = word0;
    return n;
}

// A scene of hand-made nodes at line 100, one triangle at line 10, a
// primitive index table at line 50.
fpg_chgscn scene_of(CardRig &rig, const std::vector<fpg_node> &nodes)
{
    std::vector<fpg_block> lines(nodes.size());
    std::memcpy(lines.data(), nodes.data(), nodes.size() * 16);
    rig.load(100, lines);
    std::vector<fpg_block> tri(3);
    fpg_vertex v[3] = {{-1, -1, 5, 0}, {1, -1, 5, 0}, {0, 1, 5, 0}};
    std::memcpy(tri.data(), v, 48);
    rig.load(10, tri);
    std::vector<fpg_block> idx(1);
    idx[0].w[0] = 0;
    idx[0].w[1] = 0;
    idx[0].w[2] = 0;
    idx[0].w[3] = 0;
    rig.load(50, idx);
    fpg_chgscn s{};
    for (int k = 0; k < 3; ++k) {
        s.world_min[k] = -200;
        s.world_max[k] = 200;
    }
    s.slot = 0;
    s.flags = FPG_SCN_VALID;
    s.root_node = 0;
    s.root_word0 = nodes[0].word0;
    s.root_flags = nodes[0].flags;
    s.root_word2 = nodes[0].word2;
    s.node_base = 100;
    s.prim_base = 10;
    s.primidx_base = 50;
    rig.chgscn({s});
    return s;
}

void expect_ray_error(CardRig &rig, const outIntersectRay &o, uint32_t code, float tmax)
{
    EXPECT_EQ(o.intersected, 0u);
    EXPECT_EQ(o.primitiveid, FPG_PRIM_ERROR | code) << std::hex << o.primitiveid;
    if (std::isnan(tmax)) {
        EXPECT_TRUE(std::isnan(o.rtmax));
    } else {
        EXPECT_EQ(o.rtmax, tmax);
    }
    EXPECT_TRUE(rig.reg(FPG_REG_ERROR) & FPG_ERR_RAY);
}

// after every bad case the card still answers a good ray correctly
void expect_card_still_works(CardRig &rig)
{
    fpg_chgscn good = scene_of(rig, {leaf(1, 0)});
    (void)good;
    auto out = rig.kdint({ray(0, 0, 0, 0, 0, 1, INFINITY, 99)});
    EXPECT_EQ(out[0].intersected, 1u);
    EXPECT_EQ(out[0].primitiveid, 0u);
    EXPECT_FLOAT_EQ(out[0].rtmax, 5.0f);
}

TEST(BadInput, SlotNeverLoaded)
{
    CardRig rig;
    auto out = rig.kdint({ray(0, 0, 0, 0, 0, 1, 7.f)});  // slot 0 never configured
    expect_ray_error(rig, out[0], FPG_RAYERR_NO_SCENE, 7.f);
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_KDINT), 1u);
    inIntersectRay r = ray(0, 0, 0, 0, 0, 1);
    r.rayid = (9u << FPG_RAYID_SLOT_SHIFT) | 5;  // dedicated id of an empty slot
    scene_of(rig, {leaf(1, 0)});
    out = rig.kdint({r}, FPG_ARG_DEDICATED_SLOT);
    expect_ray_error(rig, out[0], FPG_RAYERR_NO_SCENE, INFINITY);
    EXPECT_EQ(out[0].rayid, r.rayid);
    expect_card_still_works(rig);
}

TEST(BadInput, NonFiniteAndZeroRays)
{
    CardRig rig;
    scene_of(rig, {leaf(1, 0)});
    auto out = rig.kdint({ray(NAN, 0, 0, 0, 0, 1), ray(0, 0, 0, INFINITY, 0, 1),
                          ray(0, 0, 0, 0, 0, 1, NAN), ray(0, 0, 0, 0, 0, 0, 3.f),
                          ray(0, 0, 0, 0, 0, 1, -1.f), ray(0, 0, 0, 0, 0, 1, -INFINITY),
                          ray(0, 0, 0, 0, 0, 1)});
    expect_ray_error(rig, out[0], FPG_RAYERR_BAD_RAY, INFINITY);
    expect_ray_error(rig, out[1], FPG_RAYERR_BAD_RAY, INFINITY);
    expect_ray_error(rig, out[2], FPG_RAYERR_BAD_RAY, NAN);
    expect_ray_error(rig, out[3], FPG_RAYERR_ZERO_DIR, 3.f);
    // negative tmax: an ordinary miss, not an error
    EXPECT_EQ(out[4].intersected, 0u);
    EXPECT_EQ(out[4].primitiveid, 0u);
    EXPECT_EQ(out[5].primitiveid, 0u);
    EXPECT_EQ(out[6].intersected, 1u);  // the good ray among them
    EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_KDINT), 4u);
    // KdINTB reports the code in its own field
    auto b = rig.kdintb({ray(0, 0, 0, 0, 0, 0)});
    EXPECT_EQ(b[0].error, FPG_RAYERR_ZERO_DIR);
    EXPECT_EQ(b[0].hit.intersected, 0u);
}

TEST(BadInput, NodeOutsideCardRam)
{
    fpg_card_config cfg = default_config();
    cfg.ram_lines = 1024;
    CardRig rig(cfg);
    // root interior whose children lie beyond RAM
    scene_of(rig, {interior(2, 1.0f, 5000)});
    auto out = rig.kdint({ray(0, 0, 3, 0, 0, 1, INFINITY), ray(0, 0, 5, 0, 0, 1)});
    expect_ray_error(rig, out[0], FPG_RAYERR_NODE_RANGE, INFINITY);
    expect_ray_error(rig, out[1], FPG_RAYERR_NODE_RANGE, INFINITY);
    // and a node base so close to the end that node 1 is outside
    fpg_chgscn s = scene_of(rig, {interior(2, 1.0f, 1)});
    s.node_base = 1023;
    rig.chgscn({s});
    out = rig.kdint({ray(0, 0, 0, 0, 0, 1)});
    expect_ray_error(rig, out[0], FPG_RAYERR_NODE_RANGE, INFINITY);
    expect_card_still_works(rig);
}

TEST(BadInput, PrimitiveAndIndexOutsideCardRam)
{
    fpg_card_config cfg = default_config();
    cfg.ram_lines = 1024;
    CardRig rig(cfg);
    scene_of(rig, {leaf(1, 0x7fffffffu)});  // one primitive, far away
    auto out = rig.kdint({ray(0, 0, 0, 0, 0, 1)});
    expect_ray_error(rig, out[0], FPG_RAYERR_PRIM_RANGE, INFINITY);
    scene_of(rig, {leaf(3, 0xfffffff0u)});  // index table entry far away
    out = rig.kdint({ray(0, 0, 0, 0, 0, 1)});
    expect_ray_error(rig, out[0], FPG_RAYERR_INDEX_RANGE, INFINITY);
    expect_card_still_works(rig);
}

TEST(BadInput, CycleInTheTreeHitsTheStepLimit)
{
    CardRig rig;
    // node 0 -> above 1 -> above 0 -> ... (origin above both planes)
    scene_of(rig, {interior(0, -10.f, 1), interior(0, -20.f, 0)});
    auto out = rig.kdint({ray(0, 0, 0, 1, 0, 0)});
    expect_ray_error(rig, out[0], FPG_RAYERR_STEPS, INFINITY);
    // a leaf claiming 2^30 primitives, all index 0: bounded too
    fpg_chgscn s = scene_of(rig, {leaf(1u << 30, 0)});
    s.primidx_base = 1u << 20;  // zeros from here to the end of RAM: index 0
    rig.chgscn({s});
    out = rig.kdint({ray(0, 0, 0, 0, 0, 1)});
    expect_ray_error(rig, out[0], FPG_RAYERR_STEPS, INFINITY);
    expect_card_still_works(rig);
}

TEST(BadInput, StackDeeperThan85)
{
    CardRig rig;
    // a chain of interior nodes each splitting the remaining range: every
    // one pushes its above child (node 200: an empty leaf)
    std::vector<fpg_node> nodes;
    float split = 100.f;
    for (int i = 0; i < 100; ++i) {
        nodes.push_back(interior(0, split, 150));
        split *= 0.5f;
    }
    nodes.resize(151, leaf(0, 0));
    scene_of(rig, nodes);
    auto out = rig.kdint({ray(1e-30f, 0, 0, 1, 0, 0)});
    expect_ray_error(rig, out[0], FPG_RAYERR_STACK, INFINITY);
    // 85 pushes are allowed: a chain of 85 is fine
    std::vector<fpg_node> ok(nodes.begin(), nodes.begin() + 85);
    ok.push_back(leaf(0, 0));
    ok.resize(151, leaf(0, 0));
    rig.mmio_clear_errors();
    scene_of(rig, ok);
    out = rig.kdint({ray(1e-30f, 0, 0, 1, 0, 0)});
    EXPECT_EQ(out[0].primitiveid, 0u);
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
}

TEST(BadInput, RejectedSceneParameters)
{
    CardRig rig;
    fpg_chgscn good = scene_of(rig, {leaf(1, 0)});
    auto bad = [&](auto mutate) {
        fpg_chgscn s = good;
        mutate(s);
        const uint32_t before = rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_CHGSCN);
        rig.chgscn({s});
        EXPECT_EQ(rig.reg(FPG_REG_ERRCNT_BASE + FPG_ERRCNT_CHGSCN), before + 1);
        EXPECT_TRUE(rig.reg(FPG_REG_ERROR) & FPG_ERR_BAD_SCENE);
    };
    bad([](fpg_chgscn &s) { s.world_min[0] = NAN; });
    bad([](fpg_chgscn &s) { s.world_max[1] = INFINITY; });
    bad([](fpg_chgscn &s) { s.world_min[2] = 300; });  // min > max
    bad([](fpg_chgscn &s) { s.node_base = 0xffffffffu; });
    bad([](fpg_chgscn &s) { s.prim_base = 0xffffffffu; });
    bad([](fpg_chgscn &s) { s.root_flags = 7; });
    bad([](fpg_chgscn &s) { s.rsvd = 1; });
    bad([](fpg_chgscn &s) { s.slot = 16; });
    // the rejected slot 0 is unloaded: its rays say so
    EXPECT_EQ(rig.reg(FPG_REG_SCENES), 0u);
    auto out = rig.kdint({ray(0, 0, 0, 0, 0, 1)});
    expect_ray_error(rig, out[0], FPG_RAYERR_NO_SCENE, INFINITY);
    expect_card_still_works(rig);
}

TEST(BadInput, GarbageCommandStreamNeverWedgesTheCard)
{
    fpg_card_config cfg = default_config();
    cfg.ram_lines = 4096;
    cfg.outbuf_blocks = 1024;
    CardRig rig(cfg);
    Rng rng(77);
    std::vector<fpg_block> junk(200000);
    for (auto &b : junk) {
        uint32_t op = rng.below(0x30);
        uint32_t units = rng.below(8);
        b.w[0] = (rng.below(4) == 0) ? FPG_CMD(op, units) : rng.next();
        b.w[1] = rng.next();
        b.w[2] = rng.below(3) ? 0 : rng.next();
        b.w[3] = rng.next();
    }
    std::vector<fpg_block> out(4096);
    for (size_t at = 0; at < junk.size(); at += 1000) {
        ASSERT_EQ(fpg_card_write(rig.card(), &junk[at], 1000), 1000u);
        fpg_card_read(rig.card(), out.data(), out.size());  // whatever is there
    }
    EXPECT_NE(rig.reg(FPG_REG_ERROR), 0u);
    // a reset brings it back to a known state
    fpg_card_mmio_write(rig.card(), FPG_RST_RESET, FPG_RESET_KEY);
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
    expect_card_still_works(rig);
}

}  // namespace
