// SPDX-License-Identifier: MIT
// The card's clock through the library: "emu:design=..." gives the untimed
// card's hits bit for bit, Device::stats() reads the timing registers, and
// bad design specs fail with the reason.
#include <gtest/gtest.h>

#include <cstring>

#include "api_helpers.hpp"

using namespace fpgtest;

namespace {

std::vector<fpgray::Ray> bunny_rays(const fpgray::Mesh &mesh)
{
    return to_api(camera_rays(scene_camera("stanford-bunny.obj", mesh), 24, 24));
}

TEST(TimingApi, TimedDeviceGivesTheSameHits)
{
    const fpgray::Mesh mesh = fpgray::load_mesh(scene_path("stanford-bunny.obj"));
    const auto rays = bunny_rays(mesh);
    fpgray::Device plain("emu");
    const auto ref = plain.intersect(plain.upload(mesh), rays);
    for (const char *spec : {"emu:design=2Is", "emu:threads=2,design=custom,traversal=4,intersect=1,"
                                                "cache=256,stacks=128,ram_latency=18"}) {
        fpgray::Device dev(spec);
        const auto hits = dev.intersect(dev.upload(mesh), rays);
        ASSERT_EQ(hits.size(), ref.size());
        for (size_t i = 0; i < hits.size(); ++i) {
            EXPECT_EQ(hits[i].prim_id, ref[i].prim_id) << spec << " ray " << i;
            EXPECT_EQ(std::memcmp(&hits[i].t, &ref[i].t, sizeof(float)), 0) << spec;
        }
        const fpgray::CardStats s = dev.stats();
        EXPECT_TRUE(s.timed) << spec;
        EXPECT_GT(s.cycles, 0u);
        EXPECT_GE(s.last_transfer_cycles, 2 * rays.size());  // input alone: 2 cycles a ray
    }
    EXPECT_FALSE(plain.stats().timed);
    EXPECT_EQ(plain.stats().cycles, 0u);
}

TEST(TimingApi, StatisticsOfAnSDesign)
{
    const fpgray::Mesh mesh = fpgray::load_mesh(scene_path("stanford-bunny.obj"));
    const auto rays = bunny_rays(mesh);
    fpgray::Device dev("emu:design=1ILs");
    const auto hits = dev.intersect(dev.upload(mesh), rays);
    const fpgray::CardStats s = dev.stats();
    EXPECT_TRUE(s.statistics);
    EXPECT_EQ(s.traversal_instances, 1);
    EXPECT_EQ(s.intersection_instances, 1);
    ASSERT_EQ(s.fetchers.size(), 4u);  // nf, nfp, pif, pf
    EXPECT_GT(s.hit_rate_pct, 0);
    EXPECT_LE(s.hit_rate_pct, 100);
    EXPECT_DOUBLE_EQ(s.cache_latency, 3.0);
    EXPECT_GE(s.ram_latency, 18.0);
    EXPECT_GT(s.last_kdintersect_cycles, 0u);
    EXPECT_LE(s.last_kdintersect_cycles, s.last_transfer_cycles);
    // a ray that hits was traversed (t), tested (i) and fetched (nf, pf)
    size_t some_hit = 0;
    while (some_hit < rays.size() && !hits[some_hit].hit())
        ++some_hit;
    ASSERT_LT(some_hit, rays.size());
    const fpgray::RayOperations o = dev.ray_operations(uint32_t(some_hit));
    EXPECT_GT(o.t, 0u);
    EXPECT_EQ(o.t, o.nf);
    EXPECT_EQ(o.i, o.pf);
    EXPECT_GE(o.i, 1u);
    EXPECT_GT(o.latency, 27u);
    EXPECT_THROW(dev.ray_operations(uint32_t(rays.size())), fpgray::Error);
    fpgray::Device plain("emu:design=3I");  // no "s": no per-ray counts
    EXPECT_THROW(plain.ray_operations(0), fpgray::Error);
}

TEST(TimingApi, BadDesignSpecsFailWithTheReason)
{
    for (const char *spec : {"emu:design=", "emu:design=9Q", "emu:design=2Is,frobs=1",
                             "emu:design=custom,traversal=0"}) {
        try {
            fpgray::Device dev(spec);
            ADD_FAILURE() << spec << " was accepted";
        } catch (const fpgray::Error &e) {
            EXPECT_EQ(e.code(), fpgray::ErrorCode::NoDevice) << spec;
            EXPECT_NE(std::string(e.what()).find("design"), std::string::npos) << e.what();
        }
    }
}

}  // namespace
