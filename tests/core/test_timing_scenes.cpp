// SPDX-License-Identifier: MIT
// The cycle model on the meshes of shared/scenes: the timed card returns
// exactly the untimed card's results for every design of thesis table 5.1;
// the trace agrees with the traversal's own step count; cycle counts are
// deterministic whatever the thread count; more traversal instances never
// make a batch slower; the timing registers.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "brute_force.hpp"
#include "card_rig.hpp"
#include "median_tree.hpp"
#include "rays.hpp"
#include "scenes.hpp"
#include "timing_design.h"
#include "timing_model.h"

using namespace fpgtest;

namespace {

struct SceneCase {
    fpgray::Mesh mesh;
    CardImage image;
    std::vector<TestRay> rays;  // camera rays and one bounce each
};

const SceneCase &scene_case(const std::string &name)
{
    static std::map<std::string, SceneCase> cache;
    auto it = cache.find(name);
    if (it != cache.end())
        return it->second;
    SceneCase c;
    c.mesh = fpgray::load_mesh(scene_path(name));
    c.image = build_median_image(c.mesh);
    const int res = c.mesh.triangle_count() > 20000 ? 24 : 32;
    std::vector<TestRay> primary = camera_rays(scene_camera(name, c.mesh), res, res);
    // hits for the bounce directions from the card itself (untimed); the
    // bounces only need to be plausible secondary rays
    CardRig rig;
    rig.load_image(c.image);
    auto out = rig.kdint(rig.to_card_rays(primary));
    std::vector<RefHit> hits(primary.size());
    for (size_t i = 0; i < primary.size(); ++i) {
        hits[i].hit = out[i].intersected == 1;
        hits[i].t = out[i].rtmax;
        hits[i].prim = out[i].primitiveid;
    }
    c.rays = primary;
    auto bounce = bounce_rays(c.mesh, primary, hits, 9);
    c.rays.insert(c.rays.end(), bounce.begin(), bounce.end());
    return cache.emplace(name, std::move(c)).first->second;
}

fpg_scene scene_of(const CardImage &img)
{
    fpg_scene sc{};
    fpg_scene_from_chgscn(&sc, &img.scn);
    return sc;
}

struct Ram {
    std::vector<fpg_block> lines;
    fpg_ram ram{};
    explicit Ram(const CardImage &img)
    {
        lines.resize(img.first_line + img.lines.size());
        std::memset(lines.data(), 0, lines.size() * sizeof(fpg_block));
        std::memcpy(&lines[img.first_line], img.lines.data(), img.lines.size() * sizeof(fpg_block));
        ram.lines = lines.data();
        ram.nlines = lines.size();
    }
};

class TimingScene : public ::testing::TestWithParam<std::string> {};

TEST_P(TimingScene, TraceNeverChangesTheResultAndMatchesTheStepCount)
{
    const SceneCase &c = scene_case(GetParam());
    Ram ram(c.image);
    const fpg_scene sc = scene_of(c.image);
    fpg_kd_trace tr{};
    size_t multi = 0, empty = 0;
    for (int mode = 0; mode < 2; ++mode)
        for (size_t i = 0; i < c.rays.size(); ++i) {
            const inIntersectRay in = card_ray(c.rays[i], uint32_t(i));
            fpg_kd_result a, b;
            fpg_kd_intersect(&ram.ram, &sc, &in, fpg_kd_mode(mode), &a);
            fpg_kd_intersect_traced(&ram.ram, &sc, &in, fpg_kd_mode(mode), &b, &tr);
            ASSERT_EQ(std::memcmp(&a, &b, sizeof(a)), 0) << "ray " << i;
            // the traversal counts node visits + triangle tests itself
            fpg_tm_opcounts n;
            fpg_tm_count_ops(tr.ops, uint32_t(tr.n), &n);
            EXPECT_EQ(n.t + n.l + n.i, a.steps) << "ray " << i;
            // every visit after the root follows a traversal or a pop
            EXPECT_EQ(n.t + n.nfp + (a.steps ? 1u : 0u), n.t + n.l) << "ray " << i;
            for (size_t k = 0; k < tr.n; ++k) {
                if (tr.ops[k].kind == FPG_KDOP_LEAF && tr.ops[k].count > 1)
                    ++multi;
                if (tr.ops[k].kind == FPG_KDOP_LEAF && tr.ops[k].count == 0)
                    ++empty;
            }
        }
    fpg_kd_trace_free(&tr);
    EXPECT_GT(multi, 0u);  // the median tree has every kind of leaf
    EXPECT_GT(empty, 0u);
}

TEST_P(TimingScene, EveryDesignReturnsTheUntimedResultsBitForBit)
{
    const SceneCase &c = scene_case(GetParam());
    CardRig plain;
    plain.load_image(c.image);
    const auto in = plain.to_card_rays(c.rays);
    const auto ref = plain.kdint(in);
    const auto ref_occ = plain.kdint(in, 0, FPG_OP_KDOCC);
    for (size_t d = 0; d < fpg_design_count(); ++d) {
        fpg_card_config cfg = default_config();
        std::snprintf(cfg.design, sizeof(cfg.design), "%s", fpg_design_name(d));
        CardRig timed(cfg);
        timed.load_image(c.image);
        const auto out = timed.kdint(in);
        ASSERT_EQ(out.size(), ref.size());
        EXPECT_EQ(std::memcmp(out.data(), ref.data(), ref.size() * sizeof(ref[0])), 0)
            << fpg_design_name(d);
        const auto occ = timed.kdint(in, 0, FPG_OP_KDOCC);
        EXPECT_EQ(std::memcmp(occ.data(), ref_occ.data(), ref_occ.size() * sizeof(occ[0])), 0)
            << fpg_design_name(d);
        // and the card did keep time
        EXPECT_GT(timed.reg(FPG_REG_TM_LAST_CYCLES), 2 * in.size()) << fpg_design_name(d);
    }
}

INSTANTIATE_TEST_SUITE_P(Meshes, TimingScene, ::testing::ValuesIn(all_scene_names()),
                         [](const auto &p) { return scene_param_name(p.param); });

// ------------------------------------------------------------ one mesh

struct Traces {
    std::vector<fpg_kd_trace> tr;
    std::vector<fpg_tm_ray> rays;
    ~Traces()
    {
        for (auto &t : tr)
            fpg_kd_trace_free(&t);
    }
};

void trace_all(const SceneCase &c, Traces &out)
{
    Ram ram(c.image);
    const fpg_scene sc = scene_of(c.image);
    out.tr.assign(c.rays.size(), fpg_kd_trace{});
    out.rays.resize(c.rays.size());
    for (size_t i = 0; i < c.rays.size(); ++i) {
        const inIntersectRay in = card_ray(c.rays[i], uint32_t(i));
        fpg_kd_result r;
        fpg_kd_intersect_traced(&ram.ram, &sc, &in, FPG_KD_NEAREST, &r, &out.tr[i]);
        out.rays[i] = {out.tr[i].ops, uint32_t(out.tr[i].n), 0, sc.node_base, sc.prim_base, sc.primidx_base};
    }
}

uint64_t batch_cycles(const char *spec, const Traces &t, size_t batch)
{
    fpg_design d;
    char err[160];
    EXPECT_EQ(fpg_design_parse(spec, &d, err, sizeof(err)), 0) << err;
    fpg_timing *m = fpg_timing_new(&d);
    uint64_t total = 0;
    for (size_t b = 0; b + batch <= t.rays.size(); b += batch) {
        fpg_tm_batch r;
        EXPECT_EQ(fpg_timing_run(m, &t.rays[b], batch, nullptr, nullptr, &r), 0);
        total += r.last_done - r.first_enter;
    }
    fpg_timing_free(m);
    return total;
}

TEST(TimingDesigns, MoreTraversalInstancesNeverMakeABatchSlower)
{
    const SceneCase &c = scene_case("stanford-bunny.obj");
    Traces t;
    trace_all(c, t);
    // The pipeline's property, on the fixed-latency RAM (ram=0). With the
    // DDR3 (the default) it does not hold exactly, as on a real card: the
    // refresh falls elsewhere and other requests meet in a bank (bunny,
    // closed page: 6 instances 0.07% slower than 4 at 256 rays/batch),
    // docs/timing.md "The RAM".
    for (size_t batch : {64u, 256u, 1024u}) {
        uint64_t prev = UINT64_MAX;
        for (int trav : {1, 2, 3, 4, 6, 8}) {
            const std::string spec =
                "custom,ram=0,cache=64,stacks=256,traversal=" + std::to_string(trav);
            const uint64_t cyc = batch_cycles(spec.c_str(), t, batch);
            EXPECT_LE(cyc, prev) << trav << " instances, " << batch << " rays/batch";
            prev = cyc;
        }
    }
}

TEST(TimingDesigns, DoublingTraversalInstancesIsFasterWithTheDdr3)
{
    // the default RAM: each doubling of the instances gains (the step of
    // one instance may not, see above); the bunny case has fewer than 1024
    // rays
    const SceneCase &c = scene_case("stanford-bunny.obj");
    Traces t;
    trace_all(c, t);
    ASSERT_GE(t.rays.size(), 256u);
    for (size_t batch : {64u, 256u}) {
        uint64_t prev = UINT64_MAX;
        for (int trav : {1, 2, 4, 8}) {
            const std::string spec =
                "custom,cache=64,stacks=256,traversal=" + std::to_string(trav);
            const uint64_t cyc = batch_cycles(spec.c_str(), t, batch);
            EXPECT_LT(cyc, prev) << trav << " instances, " << batch << " rays/batch";
            prev = cyc;
        }
    }
}

TEST(TimingDesigns, TheThesisTrendsHold)
{
    const SceneCase &c = scene_case("sponza-dabrovic.obj");
    Traces t;
    trace_all(c, t);
    const uint64_t i1 = batch_cycles("1I", t, 1024);
    const uint64_t i1xl = batch_cycles("1IXXL", t, 1024);
    const uint64_t i4 = batch_cycles("4I", t, 1024);
    EXPECT_LT(i1xl, i1);  // bigger caches help (thesis 5.2)
    EXPECT_LT(i4, i1xl);  // more instances with the same caches help (5.3.3)
    // 5.3.3: "if we compare 1IXXL with 8I2 (using the same cache sizes), the
    // throughput for 128 r/b is roughly 4 times higher" (on classroom with
    // pbrt's tree; here the median test tree: the direction, and the
    // figure is printed; docs/timing.md compares it)
    const double gain = double(batch_cycles("1IXXL", t, 128)) / double(batch_cycles("8I2", t, 128));
    EXPECT_GT(gain, 1.2);
    std::printf("8I2 over 1IXXL at 128 rays/batch on sponza: %.2fx\n", gain);
    // bigger batches fill the pipeline: more rays per cycle
    const double small = 64.0 * (t.rays.size() / 64) / double(batch_cycles("2Is", t, 64));
    const double large = 1024.0 * (t.rays.size() / 1024) / double(batch_cycles("2Is", t, 1024));
    EXPECT_GT(large, small);
}

TEST(TimingDeterminism, SameCyclesWhateverTheThreads)
{
    const SceneCase &c = scene_case("teapot.obj");
    std::vector<uint32_t> regs[2];
    for (int k = 0; k < 2; ++k) {
        fpg_card_config cfg = default_config();
        cfg.threads = k ? 4 : 1;
        std::snprintf(cfg.design, sizeof(cfg.design), "2Is");
        CardRig rig(cfg);
        rig.load_image(c.image);
        const auto in = rig.to_card_rays(c.rays);
        rig.kdint(in);
        rig.kdint(in);  // warm caches the second time
        for (uint32_t w = FPG_REG_TM_BASE; w <= FPG_REG_TM_LAST; ++w)
            regs[k].push_back(rig.reg(w));
    }
    EXPECT_EQ(regs[0], regs[1]);
}

TEST(TimingRegisters, UntimedCardsAndDesignsWithoutStatistics)
{
    CardRig plain;
    EXPECT_EQ(plain.reg(FPG_REG_TM_STATUS), FPG_EMPTY_WORD);
    EXPECT_EQ(plain.reg(FPG_REG_TM_HIT_AVG), FPG_EMPTY_WORD);
    fpg_card_config cfg = default_config();
    std::snprintf(cfg.design, sizeof(cfg.design), "3I");
    CardRig timed(cfg);
    EXPECT_EQ(timed.reg(FPG_REG_TM_STATUS),
              FPG_TM_STATUS_TIMED | 3u << FPG_TM_STATUS_TRAV_SHIFT | 1u << FPG_TM_STATUS_ISECT_SHIFT);
    EXPECT_EQ(timed.reg(FPG_REG_TM_HIT_AVG), FPG_EMPTY_WORD);  // no "s"
    std::snprintf(cfg.design, sizeof(cfg.design), "3I,nosuchkey=1");
    EXPECT_EQ(fpg_card_new(&cfg, 0), nullptr);
}

TEST(TimingRegisters, StatisticsOfAnSDesign)
{
    const SceneCase &c = scene_case("stanford-bunny.obj");
    fpg_card_config cfg = default_config();
    std::snprintf(cfg.design, sizeof(cfg.design), "1ILs");
    CardRig rig(cfg);
    rig.load_image(c.image);
    std::vector<TestRay> batch(c.rays.begin(), c.rays.begin() + 512);
    const auto in = rig.to_card_rays(batch);
    rig.kdint(in);
    EXPECT_EQ(rig.reg(FPG_REG_TM_STATUS) & FPG_TM_STATUS_STATS, FPG_TM_STATUS_STATS);
    const uint32_t lo = rig.reg(FPG_REG_TM_CYCLES_LO), hi = rig.reg(FPG_REG_TM_CYCLES_HI);
    EXPECT_EQ(hi, 0u);
    EXPECT_EQ(lo, rig.reg(FPG_REG_TM_LAST_CYCLES));
    // the transfer cannot be faster than its input: 2 blocks a ray
    EXPECT_GE(rig.reg(FPG_REG_TM_LAST_KD), 2u * 511u);
    EXPECT_GT(lo, rig.reg(FPG_REG_TM_LAST_KD));
    // 4 fetchers on a 1I design: nf, nfp, pif, pf (4.3.3)
    ASSERT_EQ(rig.reg(FPG_REG_TM_FETCHERS), 4u);
    for (uint32_t k = 0; k < 4; ++k) {
        const uint32_t f = rig.reg(FPG_REG_TM_FETCHER + k);
        EXPECT_EQ(f >> FPG_TM_FETCHER_KIND_SHIFT, k);
        EXPECT_LE(f & FPG_TM_FETCHER_RATE_MASK, 10000u);
    }
    EXPECT_EQ(rig.reg(FPG_REG_TM_FETCHER + 4), FPG_EMPTY_WORD);
    const uint32_t hit = rig.reg(FPG_REG_TM_HIT_AVG);
    EXPECT_GT(hit, 0u);
    EXPECT_LT(hit, 10000u);
    // a hit is the cache latency (3 cycles); RAM is slower than 18
    EXPECT_EQ(rig.reg(FPG_REG_TM_CACHE_LAT), 300u);
    EXPECT_GE(rig.reg(FPG_REG_TM_RAM_LAT), 1800u);
    EXPECT_GT(rig.reg(FPG_REG_TM_OUT_AVG), rig.reg(FPG_REG_TM_RAW_AVG) - 1);
    // the per-ray counts of a chosen ray agree with the traversal's steps
    CardRig plain;
    plain.load_image(c.image);
    Ram ram(c.image);
    const fpg_scene sc = scene_of(c.image);
    for (uint32_t pick : {0u, 100u, 511u}) {
        fpg_card_mmio_write(rig.card(), FPG_REG_OFFSET(FPG_REG_TM_RAY_SELECT), pick);
        EXPECT_EQ(rig.reg(FPG_REG_TM_RAY_SELECT), pick);
        uint32_t ops[8];
        for (uint32_t w = 0; w < 8; ++w)
            ops[w] = fpg_card_mmio_read(rig.card(), FPG_REG_OFFSET(FPG_REG_TM_RAY_OPS + w));
        fpg_kd_result r;
        const inIntersectRay one = card_ray(batch[pick], pick);
        fpg_kd_intersect(&ram.ram, &sc, &one, FPG_KD_NEAREST, &r);
        EXPECT_EQ(ops[0] + ops[5] + ops[1], r.steps) << pick;  // t + l + i
        EXPECT_EQ(ops[0], ops[2]);                               // t == nf
        EXPECT_EQ(ops[1], ops[4]);                               // i == pf
        EXPECT_GT(ops[7], 27u);                                  // latency
    }
    fpg_card_mmio_write(rig.card(), FPG_REG_OFFSET(FPG_REG_TM_RAY_SELECT), 512);
    EXPECT_EQ(rig.reg(FPG_REG_TM_RAY_OPS), FPG_EMPTY_WORD);
    // a reset clears the clock
    fpg_card_mmio_write(rig.card(), FPG_RST_RESET, FPG_RESET_KEY);
    EXPECT_EQ(rig.reg(FPG_REG_TM_CYCLES_LO), 0u);
}

}  // namespace
