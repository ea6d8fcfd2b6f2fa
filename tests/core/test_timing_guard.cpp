// SPDX-License-Identifier: MIT
// A refactoring guard for the cycle model: every design of thesis table 5.1
// on two meshes (teapot, sponza), with the DDR3 and with the fixed-latency
// RAM, replays the same batches (64 and 1024 rays, caches kept between
// them, one batch behind the PCIe side's arrival times, a CHGSCN flush) and
// must reproduce, bit for bit, every ray's enter/done/out cycle and every
// statistic the model recorded before its speed work
// (timing_guard_expected.inc). These numbers are the old model's output,
// not an oracle of correctness: the hand-computed unit tests
// (test_timing_units.cpp, test_timing_ddr3.cpp) are that. A change of the
// model's behaviour (a fidelity change) regenerates the table on purpose:
//   FPGRAY_TIMING_GUARD_WRITE=1 ./test_core --gtest_filter='TimingGuard.*'
// prints it, and the commit says why the cycles changed.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "card_rig.hpp"
#include "median_tree.hpp"
#include "rays.hpp"
#include "scenes.hpp"
#include "timing_design.h"
#include "timing_model.h"

using namespace fpgtest;

namespace {

struct Expected {
    const char *mesh, *design;
    unsigned ram;
    unsigned long long cycles, hash;
};

const Expected kExpected[] = {
#include "timing_guard_expected.inc"
};

// FNV-1a over 64-bit words: any changed cycle or counter changes it
struct Fnv {
    uint64_t h = 0xcbf29ce484222325ull;
    void add(uint64_t v)
    {
        for (int i = 0; i < 8; ++i) {
            h ^= (v >> (8 * i)) & 0xff;
            h *= 0x100000001b3ull;
        }
    }
};

struct MeshTraces {
    std::vector<fpg_block> lines;
    std::vector<fpg_kd_trace> tr;
    std::vector<fpg_tm_ray> rays;
    ~MeshTraces()
    {
        for (auto &t : tr)
            fpg_kd_trace_free(&t);
    }
};

// camera rays and one bounce each, traced on the test's median tree
const MeshTraces &mesh_traces(const std::string &name)
{
    // owned, so that LeakSanitizer sees the traces freed at exit
    static std::vector<std::pair<std::string, std::unique_ptr<MeshTraces>>> cache;
    for (auto &c : cache)
        if (c.first == name)
            return *c.second;
    auto owned = std::make_unique<MeshTraces>();
    MeshTraces *m = owned.get();
    const fpgray::Mesh mesh = fpgray::load_mesh(scene_path(name));
    const CardImage img = build_median_image(mesh);
    m->lines.resize(img.first_line + img.lines.size());
    std::memset(m->lines.data(), 0, m->lines.size() * sizeof(fpg_block));
    std::memcpy(&m->lines[img.first_line], img.lines.data(), img.lines.size() * sizeof(fpg_block));
    const fpg_ram ram{m->lines.data(), m->lines.size()};
    fpg_scene sc{};
    fpg_scene_from_chgscn(&sc, &img.scn);
    std::vector<TestRay> rays = camera_rays(scene_camera(name, mesh), 32, 32);
    std::vector<RefHit> hits(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) {
        const inIntersectRay in = card_ray(rays[i], uint32_t(i));
        fpg_kd_result r;
        fpg_kd_intersect(&ram, &sc, &in, FPG_KD_NEAREST, &r);
        hits[i].hit = r.hit != 0;
        hits[i].t = r.t;
        hits[i].prim = r.prim;
    }
    const std::vector<TestRay> bounce = bounce_rays(mesh, rays, hits, 5);
    rays.insert(rays.end(), bounce.begin(), bounce.end());
    m->tr.assign(rays.size(), fpg_kd_trace{});
    m->rays.resize(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) {
        const inIntersectRay in = card_ray(rays[i], uint32_t(i));
        fpg_kd_result r;
        fpg_kd_intersect_traced(&ram, &sc, &in, FPG_KD_NEAREST, &r, &m->tr[i]);
        m->rays[i] = {m->tr[i].ops, uint32_t(m->tr[i].n), 0, sc.node_base, sc.prim_base,
                      sc.primidx_base};
    }
    cache.emplace_back(name, std::move(owned));
    return *m;
}

void add_stats(Fnv &f, const fpg_timing *t)
{
    fpg_tm_stats s;
    fpg_timing_stats(t, &s);
    for (uint64_t v : {s.cycles, s.rays, s.ram_requests, s.newray_stalls, s.stack_stalls,
                       s.window_rays, s.window_raw_sum, s.window_out_sum, s.max_in_flight,
                       s.overflows, s.ram_row_hits, s.ram_row_misses, s.ram_row_conflicts,
                       s.ram_refreshes, uint64_t(s.fetchers)})
        f.add(v);
    for (uint32_t k = 0; k < s.fetchers; ++k) {
        const fpg_tm_fetcher_stats &x = s.fetcher[k];
        for (uint64_t v : {uint64_t(x.kind), uint64_t(x.instance), x.requests, x.hits,
                           uint64_t(x.window_requests), uint64_t(x.window_hits),
                           x.hit_latency_sum, x.hit_count, x.ram_latency_sum, x.ram_count,
                           x.input_stalls, uint64_t(x.max_queue), uint64_t(x.max_ram_queue),
                           x.overflows})
            f.add(v);
    }
}

void run_batch(Fnv &f, fpg_timing *t, const fpg_tm_ray *rays, size_t n, const uint64_t *arrive)
{
    std::vector<fpg_tm_ray_time> times(n);
    fpg_tm_batch b;
    ASSERT_EQ(fpg_timing_run(t, rays, n, arrive, times.data(), &b), 0);
    for (const auto &x : times) {
        f.add(x.enter);
        f.add(x.done);
        f.add(x.out);
    }
    for (uint64_t v : {b.rays, b.first_enter, b.last_done, b.last_out, b.latency_sum,
                       b.max_in_flight})
        f.add(v);
}

// The fixed sequence of batches one guard case replays.
void run_case(const MeshTraces &m, const char *spec, Fnv &f, uint64_t *cycles)
{
    fpg_design d;
    char err[160];
    ASSERT_EQ(fpg_design_parse(spec, &d, err, sizeof(err)), 0) << err;
    fpg_timing *t = fpg_timing_new(&d);
    ASSERT_NE(t, nullptr);
    const size_t n = m.rays.size();
    for (size_t k = 0; k + 64 <= n; k += 64)
        run_batch(f, t, &m.rays[k], 64, nullptr);
    add_stats(f, t);
    for (size_t k = 0; k + 1024 <= n; k += 1024)
        run_batch(f, t, &m.rays[k], 1024, nullptr);
    add_stats(f, t);
    // a batch behind the PCIe side: rays arrive slower than FPGRayIF takes them
    std::vector<uint64_t> arrive(256);
    for (size_t i = 0; i < arrive.size(); ++i)
        arrive[i] = 40 + 5 * i + (i % 7 == 0 ? 60 : 0);
    run_batch(f, t, &m.rays[n - 256], 256, arrive.data());
    add_stats(f, t);
    fpg_timing_flush(t);
    run_batch(f, t, &m.rays[0], 512, nullptr);
    add_stats(f, t);
    fpg_tm_stats s;
    fpg_timing_stats(t, &s);
    *cycles = s.cycles;
    fpg_timing_free(t);
}

const char *const kMeshes[] = {"teapot.obj", "sponza-dabrovic.obj"};

}  // namespace

TEST(TimingGuard, EveryDesignReproducesTheRecordedCyclesBitForBit)
{
    const bool write = std::getenv("FPGRAY_TIMING_GUARD_WRITE") != nullptr;
    size_t checked = 0;
    for (const char *mesh : kMeshes) {
        const MeshTraces &m = mesh_traces(mesh);
        ASSERT_GE(m.rays.size(), 1024u);
        for (size_t di = 0; di < fpg_design_count(); ++di)
            for (unsigned ram = 0; ram < 2; ++ram) {
                const std::string spec =
                    std::string(fpg_design_name(di)) + ",ram=" + std::to_string(ram);
                Fnv f;
                uint64_t cycles = 0;
                run_case(m, spec.c_str(), f, &cycles);
                if (write) {
                    std::printf("{\"%s\", \"%s\", %u, %lluull, 0x%016llxull},\n", mesh,
                                fpg_design_name(di), ram, (unsigned long long)cycles,
                                (unsigned long long)f.h);
                    continue;
                }
                const Expected *e = nullptr;
                for (const auto &x : kExpected)
                    if (!std::strcmp(x.mesh, mesh) && !std::strcmp(x.design, fpg_design_name(di)) &&
                        x.ram == ram)
                        e = &x;
                ASSERT_NE(e, nullptr) << "no recorded case " << mesh << " " << spec;
                EXPECT_EQ(cycles, e->cycles) << mesh << " " << spec;
                EXPECT_EQ(f.h, e->hash) << mesh << " " << spec << ": a cycle or statistic changed";
                ++checked;
            }
    }
    if (write)
        GTEST_SKIP() << "table printed (FPGRAY_TIMING_GUARD_WRITE)";
    EXPECT_EQ(checked, sizeof(kExpected) / sizeof(kExpected[0]));
}
