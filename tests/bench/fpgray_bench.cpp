// SPDX-License-Identifier: MIT
// make bench: single-threaded throughput, same rays, one run, side by side:
// (a) the card model's KdINT alone, (b) the library on the in-process card
// at several batch sizes, (c) Embree rtcIntersect1 / rtcIntersect16; and
// the SAH build beside Embree's high-quality build. Each scene and ray set
// also goes to OUTDIR/bench-SCENE-RAYS.csv and its plot (.png, .svg, .gp),
// and the ratios of issue 12 targets 1 and 2 (the model against Embree and
// against its own scalar reference path, two threads against one, the
// one-ray call over the traversal) to OUTDIR/rows/kdintersect.csv.
// One-thread figures are thread CPU time, so that other load on the machine
// stretches them less, and the headline ones the best of three runs taken in
// turns; threads=2 against 1 is wall time, best of five.
// usage: fpgray-bench [OUTDIR]   (default: the current directory)
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_rows.hpp"
#include "embree_oracle.hpp"
#include "card_image.hpp"
#include "fpgray/fpgray.hpp"
#include "fpgray_card.h"
#include "kd_fast.h"
#include "plot.hpp"
#include "rays.hpp"
#include "scenes.hpp"

using namespace fpgtest;
using Clock = std::chrono::steady_clock;

namespace {

double secs(Clock::time_point a) { return std::chrono::duration<double>(Clock::now() - a).count(); }

// this thread's CPU time: what a one-thread figure costs, whatever else runs
double cpu_now()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// the whole process' CPU time: every worker thread's share
double process_cpu_now()
{
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

struct ModelRun {
    double cpu_rate = 0, wall_rate = 0;  // rays per second
    double process_cpu_rate = 0;        // rays per second of all threads' CPU time
    double first_ray_ms = 0;            // the scene's first ray: the host-side copy is made
    std::vector<fpg_block> out;         // the answers, to compare paths
};

// (a): the model alone, the whole ray set in one command, no schedule;
// kd_path FPG_KD_PATH_FAST (today's) or FPG_KD_PATH_REFERENCE (the oracle).
// One ray goes first, alone: on the fast path it makes the host-side copy
// of the scene (once per upload), which the timed batch then uses. The
// batch runs three times and the last is timed: the output buffer (a ring
// of twice the batch) has then been touched all round, so the timed run
// pays no page faults for fresh memory (costly on a virtual machine).
ModelRun model_alone(const fpgray::CompiledScene &cs, const std::vector<TestRay> &rays,
                     unsigned kd_path = FPG_KD_PATH_FAST, unsigned threads = 1)
{
    fpg_card_config cfg;
    fpg_card_config_default(&cfg);
    cfg.threads = threads;
    cfg.kd_path = kd_path;
    cfg.outbuf_blocks = 2 * uint32_t(rays.size()) + 16;
    fpg_card *card = fpg_card_new(&cfg, 0);
    fpg_chgscn scn;
    auto img = fpgtest::card_image(cs, 1, &scn);
    std::vector<fpg_block> load(img.size() + 2, fpg_block{});
    load[0].w[0] = FPG_CMD(FPG_OP_LOAD, img.size() + 1);
    load[1].w[0] = 0;
    std::memcpy(&load[2], img.data(), img.size() * 16);
    fpg_card_write(card, load.data(), load.size());
    std::vector<fpg_block> s(1 + 4);
    std::memset(s.data(), 0, s.size() * 16);
    s[0].w[0] = FPG_CMD(FPG_OP_CHGSCN, 1);
    std::memcpy(&s[1], &scn, sizeof(scn));
    fpg_card_write(card, s.data(), s.size());
    std::vector<fpg_block> in(1 + 2 * rays.size(), fpg_block{});
    in[0].w[0] = FPG_CMD(FPG_OP_KDINT, rays.size());
    for (size_t i = 0; i < rays.size(); ++i) {
        inIntersectRay r{uint32_t(i), rays[i].o[0], rays[i].o[1], rays[i].o[2], rays[i].d[0],
                         rays[i].d[1], rays[i].d[2], {rays[i].tmax}};
        std::memcpy(&in[1 + 2 * i], &r, 32);
    }
    ModelRun run;
    run.out.resize(rays.size());
    const double f0 = cpu_now();
    {
        fpg_block one[1 + 2];
        std::memcpy(one, in.data(), sizeof(one));
        one[0].w[0] = FPG_CMD(FPG_OP_KDINT, 1);
        fpg_card_write(card, one, 1 + 2);
    }
    fpg_card_read(card, run.out.data(), 1);  // overwritten by the batch
    run.first_ray_ms = 1e3 * (cpu_now() - f0);
    for (int warm = 0; warm < 2; ++warm) {
        fpg_card_write(card, in.data(), in.size());
        fpg_card_read(card, run.out.data(), run.out.size());
    }
    const double c0 = cpu_now(), p0 = process_cpu_now();
    auto t0 = Clock::now();
    fpg_card_write(card, in.data(), in.size());
    fpg_card_read(card, run.out.data(), run.out.size());
    run.wall_rate = double(rays.size()) / secs(t0);
    run.cpu_rate = double(rays.size()) / (cpu_now() - c0);
    run.process_cpu_rate = double(rays.size()) / (process_cpu_now() - p0);
    fpg_card_free(card);
    return run;
}

// the best of five runs alternating between the two thread counts, so a
// burst of other load hits both alike
// *cpu1, *cpu2: the same in rays per second of the process' CPU time; their
// ratio is the work the second thread adds (1: none), which a loaded
// machine measures where it cannot measure the wall-time gain
double threads_ratio(const fpgray::CompiledScene &cs, const std::vector<TestRay> &rays,
                     double *one, double *two, double *cpu1, double *cpu2)
{
    *one = *two = *cpu1 = *cpu2 = 0;
    for (int rep = 0; rep < 5; ++rep) {
        const ModelRun a = model_alone(cs, rays, FPG_KD_PATH_FAST, 1);
        const ModelRun b = model_alone(cs, rays, FPG_KD_PATH_FAST, 2);
        *one = std::max(*one, a.wall_rate);
        *two = std::max(*two, b.wall_rate);
        *cpu1 = std::max(*cpu1, a.process_cpu_rate);
        *cpu2 = std::max(*cpu2, b.process_cpu_rate);
    }
    return *two / *one;
}

double library(fpgray::Device &dev, const fpgray::Scene &sc, const std::vector<fpgray::Ray> &rays,
               size_t batch)
{
    std::vector<fpgray::Hit> hits(rays.size());
    const double c0 = cpu_now();
    for (size_t at = 0; at < rays.size(); at += batch)
        dev.intersect(sc, rays.data() + at, hits.data() + at, std::min(batch, rays.size() - at));
    return double(rays.size()) / (cpu_now() - c0);
}

// The one-ray call alone: a ray that misses the scene's box (the card
// answers it without a traversal), ns per call, best of five.
double box_miss_call_ns(fpgray::Device &dev, const fpgray::Scene &sc,
                        const fpgray::CompiledScene &cs)
{
    // from beyond the tree's high corner, away from it
    const float *hi = cs.bounds_max();
    const fpgray::Ray miss{{hi[0] + 1, hi[1] + 1, hi[2] + 1}, {1, 1, 1}, 1e30f};
    fpgray::Hit h;
    const int calls = 200000;
    double best = 1e30;
    for (int run = 0; run < 5; ++run) {
        const double c0 = cpu_now();
        for (int i = 0; i < calls; ++i)
            dev.intersect(sc, &miss, &h, 1);
        best = std::min(best, (cpu_now() - c0) / calls * 1e9);
        if (h.hit())
            throw std::runtime_error("the box-miss ray hit the mesh");
    }
    return best;
}

double embree1(const EmbreeScene &e, const std::vector<TestRay> &rays)
{
    const double c0 = cpu_now();
    volatile unsigned sink = 0;
    for (const auto &r : rays)
        sink = sink + e.intersect(r).prim;
    return double(rays.size()) / (cpu_now() - c0);
}

double embree16(const EmbreeScene &e, const std::vector<TestRay> &rays)
{
    const double c0 = cpu_now();
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[16];
    for (size_t at = 0; at < rays.size(); at += 16) {
        for (int k = 0; k < 16; ++k) {
            const size_t i = at + size_t(k);
            valid[k] = i < rays.size() ? -1 : 0;
            const TestRay &r = rays[std::min(i, rays.size() - 1)];
            rh.ray.org_x[k] = r.o[0], rh.ray.org_y[k] = r.o[1], rh.ray.org_z[k] = r.o[2];
            rh.ray.dir_x[k] = r.d[0], rh.ray.dir_y[k] = r.d[1], rh.ray.dir_z[k] = r.d[2];
            rh.ray.tnear[k] = 0, rh.ray.tfar[k] = r.tmax, rh.ray.mask[k] = ~0u;
            rh.ray.flags[k] = 0, rh.ray.time[k] = 0;
            rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
        }
        RTCIntersectContext ctx;
        rtcInitIntersectContext(&ctx);
        rtcIntersect16(valid, e.scene(), &ctx, &rh);
    }
    return double(rays.size()) / (cpu_now() - c0);
}

}  // namespace

// the table of one scene and ray set as CSV, and its chart drawn from it:
// the library against batch size, the batch-free references as flat lines
static void write_chart(const std::string &out, const std::string &scene, const char *pass,
                 const std::vector<std::pair<size_t, double>> &library, double a, double e1,
                 double e16)
{
    const std::string stem = out + "/bench-" + scene.substr(0, scene.find('.')) + "-" + pass;
    {
        std::ofstream csv(stem + ".csv");
        csv << "batch_size,library_mrays_per_s,model_kdint_mrays_per_s,"
               "embree_rtcIntersect1_mrays_per_s,embree_rtcIntersect16_mrays_per_s\n";
        for (const auto &[b, l] : library)
            csv << b << ',' << l / 1e6 << ',' << a / 1e6 << ',' << e1 / 1e6 << ',' << e16 / 1e6
                << '\n';
        if (!csv.flush())
            throw std::runtime_error(stem + ".csv: cannot write");
    }
    fpgex::plot_csv(stem + ".csv", stem + ".png",
                    scene + ", " + pass + " rays: one thread each", "rays per batch",
                    "throughput [Mrays/s]",
                    {{2, "libfpgray on the in-process card", {200, 40, 30}},
                     {3, "card model KdINT alone", {230, 150, 20}},
                     {4, "Embree rtcIntersect1", {30, 90, 200}},
                     {5, "Embree rtcIntersect16", {40, 150, 70}}});
    std::printf("  wrote %s.csv and its plot %s.png\n", stem.c_str(), stem.c_str());
}

static int run(const std::string &out)
{
    std::printf("FPGRay benchmark: one thread everywhere (CPU time); Mrays/s; ratios in brackets; "
                "kdintersect's fast path runs its %s kernel\n",
                fpg_kd_fast_isa());
    const fpgbench::BenchRows rows(out, "kdintersect");
    const size_t batches[] = {1, 16, 64, 256, 1024, 4096, 65536};
    for (const char *name : {"stanford-bunny.obj", "sponza-dabrovic.obj"}) {
        fpgray::Mesh mesh = fpgray::load_mesh(scene_path(name));
        EmbreeScene embree(mesh);
        auto t0 = Clock::now();
        fpgray::CompiledScene cs = fpgray::compile_scene(mesh);
        const double sah = secs(t0);
        std::printf("\n%s: %zu triangles; SAH k-d build %.3f s (%zu nodes, depth %d), Embree "
                    "high-quality build %.3f s: %.2fx Embree's time\n",
                    name, mesh.triangle_count(), sah, cs.stats().nodes, cs.stats().depth,
                    embree.build_seconds(), sah / embree.build_seconds());
        auto primary = camera_rays(scene_camera(name, mesh), 256, 256);
        auto embree_hits = embree.intersect_all(primary);
        auto secondary = bounce_rays(mesh, primary, embree_hits, 3);
        fpgray::Device dev("emu:threads=1");
        fpgray::Scene sc = dev.upload(cs);
        {
            // the scene's first ray makes the card's host-side copy of it
            // (once per upload): not a cost of the calls measured below
            fpgray::Ray r{};
            fpgray::Hit h;
            r.dir[2] = 1;
            r.tmax = 1;
            dev.intersect(sc, &r, &h, 1);
        }
        const std::string scene = std::string(name).substr(0, std::string(name).find('.'));
        for (int pass = 0; pass < 2; ++pass) {
            const std::string what = scene + (pass ? " bounce" : " primary");
            const auto &rays = pass ? secondary : primary;
            std::vector<fpgray::Ray> api(rays.size());
            for (size_t i = 0; i < rays.size(); ++i) {
                std::memcpy(api[i].org, rays[i].o, 12);
                std::memcpy(api[i].dir, rays[i].d, 12);
                api[i].tmax = rays[i].tmax;
            }
            // the headline ratios: best of three, the sides taking turns,
            // so that a burst of other load on the machine hits all alike
            double e1 = 0, e16 = 0;
            ModelRun fast, ref;
            for (int rep = 0; rep < 3; ++rep) {
                e1 = std::max(e1, embree1(embree, rays));
                e16 = std::max(e16, embree16(embree, rays));
                ModelRun f = model_alone(cs, rays);
                if (f.cpu_rate > fast.cpu_rate)
                    fast = std::move(f);
                ModelRun r = model_alone(cs, rays, FPG_KD_PATH_REFERENCE);
                if (r.cpu_rate > ref.cpu_rate)
                    ref = std::move(r);
            }
            if (fast.out.size() != ref.out.size() ||
                std::memcmp(fast.out.data(), ref.out.data(), fast.out.size() * 16) != 0)
                throw std::runtime_error(what + ": the fast path answered differently from the "
                                                "reference path");
            const double a = fast.cpu_rate;
            std::printf("  %-9s %6zu rays | Embree rtcIntersect1 %7.2f  rtcIntersect16 %7.2f | "
                        "(a) model KdINT %6.2f [%.2fx rtcIntersect1], scalar reference path %6.2f "
                        "[fast %.2fx it; answers identical]\n",
                        pass ? "secondary" : "primary", rays.size(), e1 / 1e6, e16 / 1e6, a / 1e6,
                        a / e1, ref.cpu_rate / 1e6, a / ref.cpu_rate);
            std::printf("  (a) the scene's first ray: %.1f ms on the fast path (its host-side copy is "
                        "made), %.3f ms on the reference path\n",
                        fast.first_ray_ms, ref.first_ray_ms);
            rows.add({"kdintersect", what, "model KdINT Mrays/s (1 thread)", a / 1e6, "Mrays/s",
                      "embree rtcIntersect1", e1 / 1e6});
            rows.add({"kdintersect", what, "model KdINT Mrays/s (1 thread)", a / 1e6, "Mrays/s",
                      "model scalar reference path", ref.cpu_rate / 1e6});
            double one = 0, two = 0, cpu1 = 0, cpu2 = 0;
            const double scale = threads_ratio(cs, rays, &one, &two, &cpu1, &cpu2);
            std::printf("  (a) emu threads=2: %.2f Mrays/s, %.2fx threads=1 (%.2f; wall time); "
                        "per CPU second of the process %.2fx threads=1\n",
                        two / 1e6, scale, one / 1e6, cpu2 / cpu1);
            rows.add({"kdintersect", what, "model KdINT Mrays per process CPU s, threads=2",
                      cpu2 / 1e6, "Mrays/s", "threads=1", cpu1 / 1e6});
            rows.add({"kdintersect", what, "model KdINT Mrays/s, threads=2 (wall)", two / 1e6,
                      "Mrays/s", "threads=1 (wall)", one / 1e6});
            std::printf("  (b) library, rays/batch:");
            double one_ray = 0;
            std::vector<std::pair<size_t, double>> lib;
            for (size_t b : batches) {
                const double l = library(dev, sc, api, b);
                if (b == 1)
                    one_ray = l;
                std::printf("  %zu: %.2f [%.2fx a]", b, l / 1e6, l / a);
                lib.push_back({b, l});
            }
            std::printf("\n");
            // issue 12 target 2: a one-ray call costs at most 1 us over the
            // traversal (a's time per ray)
            for (int rep = 0; rep < 2; ++rep)  // best of three, as a is
                one_ray = std::max(one_ray, library(dev, sc, api, 1));
            const double over = 1e6 / one_ray - 1e6 / a;
            std::printf("  one-ray call: %.3f us per ray, %.3f us over the traversal (target <= 1)\n",
                        1e6 / one_ray, over);
            rows.add({"one-ray call", what + " in-process", "us over the traversal", over, "us",
                      "target", 1.0});
            if (pass == 0) {
                const double ns = box_miss_call_ns(dev, sc, cs);
                std::printf("  one-ray call alone (a ray that misses the box): %.0f ns per call\n", ns);
                rows.add({"one-ray call", scene + " box miss in-process", "ns per call (no traversal)",
                          ns, "ns", "", 0});
            }
            write_chart(out, name, pass ? "secondary" : "primary", lib, a, e1, e16);
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    try {
        return run(argc > 1 ? argv[1] : ".");
    } catch (const std::exception &e) {
        std::fprintf(stderr, "fpgray-bench: %s\n", e.what());
        return 1;
    }
}
