// SPDX-License-Identifier: MIT
// A Device over several cards (issue 12, target 5): every batch split
// across the cards gives, ray for ray, what one card gives (bit for bit)
// and what Embree gives; results stay in order (checked against rays whose
// answers are known in closed form); a card that fails in the middle of a
// batch gives an error naming it and loses no result.
//
// The group under test is $FPGRAY_TEST_GROUP (in the two-card guest:
// "all"), else two in-process cards; the one-card reference is
// $FPGRAY_TEST_DEVICE's card, else another in-process card.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "../../api/src/group_chunks.hpp"
#include "api_helpers.hpp"
#include "fpgray/FPGRay.h"

using namespace fpgtest;
using fpgray::Error;
using fpgray::ErrorCode;

namespace {

std::string group_name()
{
    const char *g = std::getenv("FPGRAY_TEST_GROUP");
    return (g && *g) ? g : "emu:card=0,threads=1,ram_mib=64+emu:card=1,threads=1,ram_mib=64";
}

bool in_process() { return group_name().rfind("emu", 0) == 0; }

std::string reference_name() { return in_process() ? "emu:ram_mib=64" : test_device_name(); }

// The Error fn throws, or a test failure.
Error thrown(const std::function<void()> &fn)
{
    try {
        fn();
    } catch (const Error &e) {
        return e;
    }
    ADD_FAILURE() << "no error";
    return Error(ErrorCode::System, "none");
}

bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Hit for hit, bit for bit.
void expect_identical(const std::vector<fpgray::Hit> &a, const std::vector<fpgray::Hit> &b)
{
    ASSERT_EQ(a.size(), b.size());
    size_t differ = 0;
    for (size_t i = 0; i < a.size(); ++i)
        if (a[i].prim_id != b[i].prim_id || a[i].error != b[i].error ||
            !same_bits(a[i].t, b[i].t) || !same_bits(a[i].u, b[i].u) ||
            !same_bits(a[i].v, b[i].v)) {
            if (differ++ < 5)
                ADD_FAILURE() << "ray " << i << ": prim " << a[i].prim_id << " vs " << b[i].prim_id
                              << ", t " << a[i].t << " vs " << b[i].t;
        }
    EXPECT_EQ(differ, 0u);
}

std::vector<fpgray::Ray> repeated(const std::vector<TestRay> &base, size_t copies)
{
    auto one = to_api(base);
    std::vector<fpgray::Ray> rays;
    for (size_t k = 0; k < copies; ++k)
        rays.insert(rays.end(), one.begin(), one.end());
    return rays;
}

// Rays whose answers are known without tracing, each different from every
// other: ray i starts at (x_i, y_i, 0) along +z towards the quad at z = 1;
// even rays stop short (a miss answers t = its own tmax, unique), odd rays
// hit at t = 1 with barycentrics that follow x_i, y_i.
struct KnownRays {
    std::vector<fpgray::Ray> rays;
    explicit KnownRays(size_t n)
    {
        for (size_t i = 0; i < n; ++i) {
            const float x = -0.9f + 1.8f * float(i % 1000) / 1000.f;
            const float y = -0.9f + 1.8f * float(i / 1000 % 1000) / 1000.f;
            const float tmax = (i % 2) ? 8.f : 0.25f + float(i) * 1e-6f;
            rays.push_back(ray_z(x, y, tmax));
        }
    }
    void expect_answers(const std::vector<fpgray::Hit> &hits) const
    {
        ASSERT_EQ(hits.size(), rays.size());
        size_t wrong = 0;
        for (size_t i = 0; i < rays.size(); ++i) {
            const fpgray::Hit &h = hits[i];
            const bool ok = (i % 2) ? h.hit() && std::fabs(h.t - 1.f) < 1e-6f && h.error == 0
                                    : !h.hit() && same_bits(h.t, rays[i].tmax) && h.error == 0;
            if (!ok && wrong++ < 5)
                ADD_FAILURE() << "ray " << i << ": hit " << h.hit() << " t " << h.t;
        }
        EXPECT_EQ(wrong, 0u);
    }
};

TEST(DeviceGroup, NamesItsCards)
{
    fpgray::Device g(group_name());
    EXPECT_GE(g.card_count(), 2u);
    EXPECT_NE(g.info().backend.find("group of"), std::string::npos) << g.info().backend;
    EXPECT_EQ(fpgray::Device(reference_name()).card_count(), 1u);
    // a member named twice would be one card counted twice; empty members
    for (const char *bad : {"emu+emu", "emu:card=3+", "+emu", "emu++emu:card=1", "emu+all"})
        EXPECT_EQ(thrown([&] { fpgray::Device d(bad); }).code(), ErrorCode::NoDevice) << bad;
    if (in_process() && ::access("/dev/fpgray0", F_OK) != 0) {
        Error e = thrown([] { fpgray::Device d("all"); });
        EXPECT_EQ(e.code(), ErrorCode::NoDevice);
        EXPECT_NE(std::string(e.what()).find("/dev/fpgray"), std::string::npos) << e.what();
    }
}

class GroupMeshes : public ::testing::TestWithParam<std::string> {};

TEST_P(GroupMeshes, EqualsOneCardBitForBitAndEmbree)
{
    const MeshCase &c = mesh_case(GetParam());
    fpgray::Device one(reference_name());
    fpgray::Device group(group_name());
    fpgray::Scene s1 = one.upload(c.mesh);
    fpgray::Scene sg = group.upload(c.mesh);
    for (int pass = 0; pass < 2; ++pass) {
        const auto &base = pass ? c.bounce : c.primary;
        // three copies: enough rays for every card to take many chunks
        auto rays = repeated(base, 3);
        auto want = one.intersect(s1, rays);
        auto got = group.intersect(sg, rays);
        expect_identical(got, want);
        // and against Embree, the independent oracle (first copy)
        std::vector<fpgray::Hit> first(got.begin(), got.begin() + long(base.size()));
        CompareStats st = judge(c, base, first, pass ? c.ref_bounce : c.ref_primary);
        EXPECT_TRUE(st.ok()) << st.summary();
        EXPECT_GT(st.hits, base.size() / 20);
        // occlusion splits the same way
        EXPECT_EQ(group.occluded(sg, rays), one.occluded(s1, rays));
    }
}

INSTANTIATE_TEST_SUITE_P(Meshes, GroupMeshes,
                         ::testing::Values("stanford-bunny.obj", "sponza-dabrovic.obj"),
                         [](const auto &p) { return scene_param_name(p.param); });

// The chunks a group cuts a call into, claimed one after the other as the
// cards would take them.
std::vector<size_t> chunks_of(const fpgray::detail::ChunkRule &rule, size_t cards, size_t n)
{
    std::vector<size_t> out;
    for (size_t left = n; left;) {
        const size_t c = fpgray::detail::group_chunk_rays(rule, cards, n, left, size_t(1) << 18);
        if (c == 0 || c > left) {
            ADD_FAILURE() << "chunk of " << c << " rays with " << left << " left";
            break;
        }
        out.push_back(c);
        left -= c;
    }
    return out;
}

TEST(DeviceGroup, ACallOfAFewMinimumChunksGoesInEqualSharesToTheCards)
{
    // a call that the guided chunks do not reach past the floor (at most
    // cards x per_card minimum chunks) is cut into equal chunks whose count
    // is a multiple of the cards, each no longer than the minimum: every
    // card gets the same number of them when the cards are alike
    for (const auto &rule : {fpgray::detail::kInProcessChunks, fpgray::detail::kKernelChunks}) {
        for (size_t cards : {2, 3, 4}) {
            std::vector<size_t> sizes = {12029, 36864, 48077, 147456};
            for (size_t k = 1; k <= rule.per_card; ++k)
                for (long d : {-1L, 0L, 1L, 777L})
                    sizes.push_back(size_t(long(k * cards * rule.min_rays) + d));
            for (size_t n : sizes) {
                if (n > cards * rule.per_card * rule.min_rays)
                    continue;
                const std::vector<size_t> c = chunks_of(rule, cards, n);
                size_t sum = 0, lo = n, hi = 0;
                for (size_t x : c) {
                    sum += x;
                    lo = std::min(lo, x);
                    hi = std::max(hi, x);
                }
                const size_t q = (n + cards * rule.min_rays - 1) / (cards * rule.min_rays);
                EXPECT_EQ(sum, n);
                EXPECT_EQ(c.size(), cards * q) << n << " rays, " << cards << " cards";
                EXPECT_LE(hi, rule.min_rays) << n << " rays, " << cards << " cards";
                EXPECT_LE(hi - lo, cards * q) << n << " rays, " << cards << " cards";
            }
        }
    }
    // the case that showed it: 2 cards behind the driver, 48,077 rays were
    // 16,384 + 16,384 + 15,309, two chunks on one card
    EXPECT_EQ(chunks_of(fpgray::detail::kKernelChunks, 2, 48077).size(), 4u);
}

TEST(DeviceGroup, AnyCallIsCutIntoChunksThatCoverItOnce)
{
    // long calls too: guided chunks, then the floor, never past the batch limit
    for (const auto &rule : {fpgray::detail::kInProcessChunks, fpgray::detail::kKernelChunks})
        for (size_t cards : {1, 2, 3, 8})
            for (size_t n : {1, 2, 1023, 1024, 1025, 99999, 700001, 4000000}) {
                size_t sum = 0;
                for (size_t x : chunks_of(rule, cards, n)) {
                    sum += x;
                    EXPECT_LE(x, size_t(1) << 18);
                }
                EXPECT_EQ(sum, size_t(n)) << n << " rays, " << cards << " cards";
            }
}

TEST(DeviceGroup, KeepsTheOrderOfEveryRay)
{
    fpgray::Device group(group_name());
    fpgray::Scene s = group.upload(quad_at(1));
    // sizes around the split: whole to one card, two chunks, many chunks,
    // and more than a batch per chunk
    for (size_t n : {size_t(1), size_t(1024), size_t(1025), size_t(40000), size_t(700001)}) {
        KnownRays k(n);
        k.expect_answers(group.intersect(s, k.rays));
    }
    // many small calls in a row (each on the card the thread used last) stay right
    KnownRays k(64);
    for (size_t i = 0; i < k.rays.size(); ++i) {
        auto h = group.intersect(s, {k.rays[i]});
        EXPECT_EQ(h[0].hit(), bool(i % 2)) << i;
    }
}

// Renderer threads tracing one ray per call (the thesis' usage, pbrt's
// Intersect) share the group: each small call takes an idle card, and every
// answer still belongs to its own ray.
TEST(DeviceGroup, OneRayCallsFromSeveralThreadsEachGetTheirOwnAnswer)
{
    fpgray::Device group(group_name());
    fpgray::Scene s = group.upload(quad_at(1));
    KnownRays k(4000);
    std::vector<fpgray::Hit> hits(k.rays.size());
    std::vector<std::thread> threads;
    const size_t nthreads = 4;
    for (size_t t = 0; t < nthreads; ++t)
        threads.emplace_back([&, t] {
            for (size_t i = t; i < k.rays.size(); i += nthreads)
                hits[i] = group.intersect(s, {k.rays[i]})[0];
        });
    for (auto &th : threads)
        th.join();
    k.expect_answers(hits);
}

TEST(DeviceGroup, JobsSplitAcrossTheCardsToo)
{
    fpgray::Device group(group_name());
    fpgray::Scene s = group.upload(quad_at(1));
    KnownRays a(300000), b(5000);
    std::vector<fpgray::Hit> ha(a.rays.size()), hb(b.rays.size());
    fpgray::Job ja = group.submit_intersect(s, a.rays.data(), ha.data(), ha.size());
    fpgray::Job jb = group.submit_intersect(s, b.rays.data(), hb.data(), hb.size());
    auto sync = group.intersect(s, a.rays);  // meanwhile, from this thread
    ja.get();
    jb.get();
    a.expect_answers(ha);
    b.expect_answers(hb);
    a.expect_answers(sync);
}

TEST(DeviceGroup, CallsForOneCardAreRefused)
{
    fpgray::Device group(group_name());
    EXPECT_EQ(thrown([&] { group.read_register(FPG_REG_RESETS); }).code(), ErrorCode::NotSupported);
    EXPECT_EQ(thrown([&] { group.transfer(fpgray::Transfer()); }).code(), ErrorCode::NotSupported);
    // a scene of one card is not the group's, nor the other way round
    fpgray::Device one(reference_name());
    fpgray::Scene s1 = one.upload(quad_at(1));
    fpgray::Scene sg = group.upload(quad_at(1));
    EXPECT_EQ(thrown([&] { group.intersect(s1, {ray_z(0, 0)}); }).code(),
              ErrorCode::InvalidArgument);
    EXPECT_EQ(thrown([&] { one.intersect(sg, {ray_z(0, 0)}); }).code(),
              ErrorCode::InvalidArgument);
    FPGRay thesis(group_name().c_str());
    EXPECT_FALSE(thesis.connected());
}

// ---- one card failing -----------------------------------------------------

// Two fresh in-process cards (names used by no other test), the second
// with a fault.
std::string faulty_pair(int id, const std::string &fault)
{
    return "emu:card=" + std::to_string(100 + 2 * id) + ",threads=1,ram_mib=16+emu:card=" +
           std::to_string(101 + 2 * id) + ",threads=1,ram_mib=16," + fault;
}

TEST(DeviceGroup, ACardHangingMidBatchIsAnErrorAndLosesNoResult)
{
    if (!in_process())
        GTEST_SKIP() << "needs the in-process card's fault injection";
    // card 1 hangs in its first transfer of more than 3000 blocks: its
    // first chunk of rays (the scene's upload is far smaller)
    fpgray::Device group(faulty_pair(0, "fault_stall_after=3000"));
    fpgray::Scene s = group.upload(quad_at(1));
    KnownRays k(200000);
    std::vector<fpgray::Hit> hits(k.rays.size());
    Error e = thrown([&] { group.intersect(s, k.rays.data(), hits.data(), hits.size()); });
    EXPECT_EQ(e.code(), ErrorCode::Timeout) << e.what();
    EXPECT_NE(std::string(e.what()).find("card 1 of 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("every result is written"), std::string::npos)
        << e.what();
    k.expect_answers(hits);  // the other card traced the hung card's rays
    // the hung card was reset (its scene is lost): said, not a silent miss
    Error lost = thrown([&] { group.intersect(s, k.rays); });
    EXPECT_EQ(lost.code(), ErrorCode::SceneLost) << lost.what();
    EXPECT_NE(std::string(lost.what()).find("card 1 of 2"), std::string::npos) << lost.what();
    // uploaded again, both cards work
    s = group.upload(quad_at(1));
    k.expect_answers(group.intersect(s, k.rays));
}

TEST(DeviceGroup, ACardResetMidBatchIsAnErrorAndLosesNoResult)
{
    if (!in_process())
        GTEST_SKIP() << "needs the in-process card's fault injection";
    // card 1 is reset before its 4th transfer (2 to upload, then its second
    // chunk), as the driver does after another process' timeout
    fpgray::Device group(faulty_pair(1, "fault_reset_at=4"));
    fpgray::Scene s = group.upload(quad_at(1));
    KnownRays k(300000);
    std::vector<fpgray::Hit> hits(k.rays.size());
    Error e = thrown([&] { group.intersect(s, k.rays.data(), hits.data(), hits.size()); });
    EXPECT_EQ(e.code(), ErrorCode::SceneLost) << e.what();
    EXPECT_NE(std::string(e.what()).find("card 1 of 2"), std::string::npos) << e.what();
    k.expect_answers(hits);
}

TEST(DeviceGroup, EveryCardFailingLeavesNoRayLookingAnswered)
{
    if (!in_process())
        GTEST_SKIP() << "needs the in-process card's fault injection";
    fpgray::Device group("emu:card=120,threads=1,ram_mib=16,fault_stall_after=3000+"
                         "emu:card=121,threads=1,ram_mib=16,fault_stall_after=3000");
    fpgray::Scene s = group.upload(quad_at(1));
    KnownRays k(100000);
    std::vector<fpgray::Hit> hits(k.rays.size());
    Error e = thrown([&] { group.intersect(s, k.rays.data(), hits.data(), hits.size()); });
    EXPECT_EQ(e.code(), ErrorCode::Timeout) << e.what();
    EXPECT_NE(std::string(e.what()).find("not answered"), std::string::npos) << e.what();
}

TEST(DeviceGroup, AnUploadOneCardRefusesTakesNothingFromTheOthers)
{
    if (!in_process())
        GTEST_SKIP() << "needs two in-process cards of different sizes";
    // card 1 has 1 MiB of RAM (65,536 lines): a grid of 28,800 triangles
    // (86,400 vertex lines) does not fit there, it does on card 0
    const std::string big = "emu:card=130,threads=1,ram_mib=16";
    fpgray::Device group(big + "+emu:card=131,threads=1,ram_mib=1");
    fpgray::Mesh grid;
    const int n = 120;
    for (int y = 0; y <= n; ++y)
        for (int x = 0; x <= n; ++x)
            grid.positions.insert(grid.positions.end(), {float(x), float(y), 1.f});
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const uint32_t a = uint32_t(y * (n + 1) + x), b = a + 1, c = a + n + 1, d = c + 1;
            grid.indices.insert(grid.indices.end(), {a, b, d, a, d, c});
        }
    Error e = thrown([&] { group.upload(grid); });
    EXPECT_EQ(e.code(), ErrorCode::SceneTooLarge) << e.what();
    EXPECT_NE(std::string(e.what()).find("card 1 of 2"), std::string::npos) << e.what();
    // card 0 gave its slot and RAM back: all 16 slots are free there
    fpgray::Device first(big);
    std::vector<fpgray::Scene> all;
    for (int i = 0; i < 16; ++i)
        all.push_back(first.upload(quad_at(float(i + 1))));
    EXPECT_EQ(all[0].first_line(), 1u);
}

}  // namespace
