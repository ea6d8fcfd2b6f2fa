// SPDX-License-Identifier: MIT
// kdintersect on the card model against the brute-force oracle, on every
// mesh in shared/scenes: primary rays and one diffuse bounce.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <map>

#include "brute_force.hpp"
#include "card_rig.hpp"
#include "compare.hpp"
#include "median_tree.hpp"
#include "rays.hpp"
#include "scenes.hpp"

using namespace fpgtest;

namespace {

struct Case {
    fpgray::Mesh mesh;
    CardImage image;
    std::vector<TestRay> primary, bounce;
    std::vector<RefHit> ref_primary, ref_bounce;
};

// Built once per mesh: the brute-force reference is the slow part.
const Case &scene_case(const std::string &name)
{
    static std::map<std::string, Case> cache;
    auto it = cache.find(name);
    if (it != cache.end())
        return it->second;
    Case c;
    c.mesh = fpgray::load_mesh(scene_path(name));
    c.image = build_median_image(c.mesh);
    const bool big = c.mesh.triangle_count() > 20000;
    const int res = big ? 40 : 64;
    c.primary = camera_rays(scene_camera(name, c.mesh), res, res);
    c.ref_primary = brute_force_nearest(c.mesh, c.primary);
    c.bounce = bounce_rays(c.mesh, c.primary, c.ref_primary, 5);
    c.ref_bounce = brute_force_nearest(c.mesh, c.bounce);
    return cache.emplace(name, std::move(c)).first->second;
}

CompareStats judge(const fpgray::Mesh &mesh, const std::vector<TestRay> &rays,
                   const std::vector<outIntersectRay> &out, const std::vector<RefHit> &ref)
{
    CompareStats st;
    for (size_t i = 0; i < rays.size(); ++i) {
        EXPECT_EQ(out[i].rayid, uint32_t(i));
        Observed o;
        o.hit = out[i].intersected == 1;
        o.t = out[i].rtmax;
        o.prim = out[i].primitiveid;
        if (!o.hit) {
            EXPECT_EQ(out[i].primitiveid, 0u);
            EXPECT_EQ(out[i].rtmax, rays[i].tmax);  // rtmax kept on a miss
        }
        compare_one(mesh, rays[i], o, ref[i], st, i);
    }
    return st;
}

class Scenes : public ::testing::TestWithParam<std::string> {};

TEST_P(Scenes, NearestHitMatchesBruteForce)
{
    const Case &c = scene_case(GetParam());
    CardRig rig;
    rig.load_image(c.image);
    for (int pass = 0; pass < 2; ++pass) {
        const auto &rays = pass ? c.bounce : c.primary;
        const auto &ref = pass ? c.ref_bounce : c.ref_primary;
        auto out = rig.kdint(rig.to_card_rays(rays));
        CompareStats st = judge(c.mesh, rays, out, ref);
        EXPECT_TRUE(st.ok()) << GetParam() << (pass ? " bounce: " : " primary: ") << st.summary();
        EXPECT_GT(st.hits, 0u);
        RecordProperty(pass ? "bounce" : "primary", st.summary());
    }
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
    EXPECT_EQ(rig.reg(FPG_REG_RAYS_LO), uint32_t(c.primary.size() + c.bounce.size()));
}

TEST_P(Scenes, OcclusionMatchesBruteForce)
{
    const Case &c = scene_case(GetParam());
    CardRig rig;
    rig.load_image(c.image);
    // shadow-ray-like: bounce rays cut to half the reference distance or 1
    std::vector<TestRay> rays = c.bounce;
    for (size_t i = 0; i < rays.size(); ++i)
        rays[i].tmax = c.ref_bounce[i].hit ? float(c.ref_bounce[i].t * (i % 2 ? 0.5 : 2.0)) : 1.0f;
    auto any = brute_force_any(c.mesh, rays);
    auto out = rig.kdint(rig.to_card_rays(rays), 0, FPG_OP_KDOCC);
    size_t wrong = 0, occluded = 0, guarded = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        occluded += any[i];
        if ((out[i].intersected == 1) != any[i]) {
            // only rays whose nearest hit sits within float error of tmax
            // may disagree
            const double t = c.ref_bounce[i].t;
            if (c.ref_bounce[i].hit &&
                within_pbrt_guard(c.mesh, rays[i], c.ref_bounce[i].prim, t))
                ++guarded;
            else if (!(c.ref_bounce[i].hit && std::fabs(t - rays[i].tmax) < 1e-4 * t))
                ++wrong;
        }
        EXPECT_EQ(out[i].rtmax, rays[i].tmax);
        EXPECT_EQ(out[i].rayid, uint32_t(i));
    }
    EXPECT_EQ(wrong, 0u);
    EXPECT_LE(guarded * 100, rays.size());
    EXPECT_GT(occluded, 0u);
}

TEST_P(Scenes, BarycentricsMatchTheOracle)
{
    const Case &c = scene_case(GetParam());
    CardRig rig;
    rig.load_image(c.image);
    auto out = rig.kdintb(rig.to_card_rays(c.primary));
    auto plain = rig.kdint(rig.to_card_rays(c.primary));
    size_t checked = 0;
    for (size_t i = 0; i < c.primary.size(); ++i) {
        // KdINTB finds exactly what KdINT finds
        ASSERT_EQ(std::memcmp(&out[i].hit, &plain[i], 16), 0) << i;
        if (out[i].hit.intersected && c.ref_primary[i].hit &&
            out[i].hit.primitiveid == c.ref_primary[i].prim) {
            EXPECT_NEAR(out[i].b1, c.ref_primary[i].u, 1e-4);
            EXPECT_NEAR(out[i].b2, c.ref_primary[i].v, 1e-4);
            ++checked;
        }
        EXPECT_EQ(out[i].error, 0u);
    }
    EXPECT_GT(checked, 0u);
}

INSTANTIATE_TEST_SUITE_P(AllMeshes, Scenes, ::testing::ValuesIn(all_scene_names()),
                         [](const auto &p) { return scene_param_name(p.param); });

TEST(KdIntersect, ThreadsGiveBitIdenticalResults)
{
    const Case &c = scene_case("stanford-bunny.obj");
    fpg_card_config one = default_config(), two = default_config();
    two.threads = 3;
    CardRig a(one), b(two);
    a.load_image(c.image);
    b.load_image(c.image);
    auto ra = a.kdint(a.to_card_rays(c.bounce));
    auto rb = b.kdint(b.to_card_rays(c.bounce));
    ASSERT_EQ(ra.size(), rb.size());
    EXPECT_EQ(std::memcmp(ra.data(), rb.data(), ra.size() * sizeof(ra[0])), 0);
    EXPECT_EQ(a.reg(FPG_REG_RAYS_LO), b.reg(FPG_REG_RAYS_LO));
}

TEST(KdIntersect, SixteenSlotsAndDedicatedSceneIds)
{
    const Case &box = scene_case("cornell_box.obj");
    const Case &pot = scene_case("teapot.obj");
    CardRig rig;
    // two scenes at different places in RAM
    CardImage img_box = build_median_image(box.mesh, 3, 22, 1);
    CardImage img_pot = build_median_image(pot.mesh, 3, 22, uint32_t(1 + img_box.lines.size()));
    rig.load_image(img_box, 3);
    rig.load_image(img_pot, 11);
    EXPECT_EQ(rig.reg(FPG_REG_SCENES), (1u << 3) | (1u << 11));
    EXPECT_EQ((rig.reg(FPG_REG_STATUS) & FPG_STATUS_SLOT_MASK) >> FPG_STATUS_SLOT_SHIFT, 11u);

    // current slot (11, the last CHGSCN): teapot
    auto cur = rig.kdint(rig.to_card_rays(pot.primary));
    CompareStats st = judge(pot.mesh, pot.primary, cur, pot.ref_primary);
    EXPECT_TRUE(st.ok()) << st.summary();

    // dedicated ids: every ray names its slot in rayid bits 31..28
    std::vector<inIntersectRay> mixed;
    std::vector<std::pair<int, size_t>> origin;
    for (size_t i = 0; i < std::max(box.primary.size(), pot.primary.size()); ++i)
        for (int s = 0; s < 2; ++s) {
            const Case &c = s ? pot : box;
            if (i >= c.primary.size())
                continue;
            auto r = rig.to_card_rays({c.primary[i]})[0];
            r.rayid = (uint32_t(s ? 11 : 3) << FPG_RAYID_SLOT_SHIFT) | uint32_t(mixed.size());
            mixed.push_back(r);
            origin.emplace_back(s, i);
        }
    auto out = rig.kdint(mixed, FPG_ARG_DEDICATED_SLOT);
    CompareStats sb, sp;
    for (size_t k = 0; k < out.size(); ++k) {
        EXPECT_EQ(out[k].rayid, mixed[k].rayid);
        const Case &c = origin[k].first ? pot : box;
        Observed o{out[k].intersected == 1, out[k].rtmax, out[k].primitiveid};
        compare_one(c.mesh, c.primary[origin[k].second], o, c.ref_primary[origin[k].second],
                    origin[k].first ? sp : sb, origin[k].second);
    }
    EXPECT_TRUE(sb.ok()) << sb.summary();
    EXPECT_TRUE(sp.ok()) << sp.summary();
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
}

TEST(KdIntersect, RootLeafWithAllPrimitives)
{
    const Case &c = scene_case("cornell_box.obj");
    CardRig rig;
    CardImage img = build_median_image(c.mesh, 1000, 0);  // the root is a leaf
    ASSERT_EQ(img.nodes, 1u);
    ASSERT_EQ(img.scn.root_flags, FPG_NODE_LEAF);
    rig.load_image(img);
    auto out = rig.kdint(rig.to_card_rays(c.primary));
    CompareStats st = judge(c.mesh, c.primary, out, c.ref_primary);
    EXPECT_TRUE(st.ok()) << st.summary();
}

TEST(KdIntersect, RootLeafWithOneAndWithNoPrimitive)
{
    fpgray::Mesh m;
    m.positions = {-1, -1, 3, 1, -1, 3, 0, 1, 3};
    m.indices = {0, 1, 2};
    CardRig rig;
    CardImage img = build_median_image(m);
    ASSERT_EQ(img.nodes, 1u);
    rig.load_image(img);
    inIntersectRay r{7, 0, 0, 0, 0, 0, 1, {INFINITY}};
    auto out = rig.kdint({r});
    EXPECT_EQ(out[0].intersected, 1u);
    EXPECT_EQ(out[0].primitiveid, 0u);
    EXPECT_FLOAT_EQ(out[0].rtmax, 3.0f);

    // the same scene with an empty root leaf: every ray misses
    fpg_chgscn empty = img.scn;
    empty.root_word2 = 0;
    empty.root_word0 = 0;
    rig.chgscn({empty});
    out = rig.kdint({r});
    EXPECT_EQ(out[0].intersected, 0u);
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
}

TEST(KdIntersect, EmptyAndMultiPrimitiveLeavesAreExercised)
{
    const Case &c = scene_case("teapot.obj");
    EXPECT_GT(c.image.empty_leaves, 0u);
    EXPECT_GT(c.image.multi_leaves, 0u);
    EXPECT_GT(c.image.leaves - c.image.empty_leaves - c.image.multi_leaves, 0u);
}

}  // namespace
