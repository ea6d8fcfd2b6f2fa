// SPDX-License-Identifier: MIT
// The fast kdintersect alone (fpg_kd_fast_run over a host-side scene copy,
// no card protocol around it) beside Embree rtcIntersect1 and the scalar
// reference path, one thread each, on fpgray-bench's rays (256x256 camera
// rays of bunny and sponza and one diffuse bounce per camera hit): the
// quick loop for working on kd_fast.c, and what perf profiles.
// Thread CPU time, best of N taken in turns; every answer of the fast path
// is checked against the reference path's, field by field.
// usage: fpgray-kd-bench [--reps N] [--only bunny|sponza] [--pass primary|bounce]
//                        [--fast-only SECONDS]   (loop the fast path, for perf record)
//                        [--stats]   (per ray: nodes, leaves, triangle tests, repeats)
//                        [--two-threads]   (wall time of two plain threads, each on
//                        its half of the rays, against one: the card's pool left out)
//                        [--locality]   (where a ray's time goes: the same rays in
//                        other orders, run twice, and with the copy's lines flushed)
//                        [--rows BENCH_DIR]   (make bench's rows, group kdintersect-fast)
#include <time.h>

#include <algorithm>
#include <random>
#include <chrono>
#include <cstdio>
#include <thread>
#include <unordered_set>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bench_rows.hpp"
#include "card_image.hpp"
#include "embree_oracle.hpp"
#include "fpgray/fpgray.hpp"
#include "kd_fast.h"
#include "kd_host_scene.h"
#include "rays.hpp"
#include "scenes.hpp"

using namespace fpgtest;

namespace {

double cpu_now()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// A Morton code of the ray's origin in the scene's box (10 bits an axis)
// under its direction octant: rays next to each other in this order start
// close together and go the same way.
uint64_t locality_key(const fpg_host_scene &hs, const inIntersectRay &r)
{
    const float o[3] = {r.ox, r.oy, r.oz};
    uint32_t q[3];
    for (int k = 0; k < 3; ++k) {
        const float u = (o[k] - hs.bmin[k]) / (hs.bmax[k] - hs.bmin[k]);
        q[k] = uint32_t(std::min(std::max(u, 0.f), 1.f) * 1023);
    }
    uint64_t m = 0;
    for (int b = 9; b >= 0; --b)
        for (int k = 0; k < 3; ++k)
            m = (m << 1) | ((q[k] >> b) & 1);
    const uint64_t octant = (r.dx < 0) | ((r.dy < 0) << 1) | ((r.dz < 0) << 2);
    return (octant << 30) | m;
}

// --locality: the fast path's time per ray (ns) on the same rays run in
// other ways, to tell cache misses from arithmetic. Orders: as generated
// (pixel order), shuffled, sorted by locality_key (whole set, and within
// windows of 512 rays, the library's DMA period), and every ray twice in a
// row (the second run finds its lines in cache: the cost without misses).
// Then 300 single rays, each after flushing (clflush) the scene copy's
// lines: all of them, the nodes only, the ids and triangles only, none
// (the ray run just before), and all again for a ray just run (its branches
// seen once: what the branch predictor adds).
void locality(const char *name, const char *pass, const fpg_host_scene &hs,
              const std::vector<fpg_kd_job> &jobs, int reps)
{
    auto sorted = [&](size_t window) {
        std::vector<fpg_kd_job> v(jobs);
        for (size_t w = 0; w < v.size(); w += window)
            std::stable_sort(v.begin() + long(w), v.begin() + long(std::min(v.size(), w + window)),
                             [&](const fpg_kd_job &a, const fpg_kd_job &b) {
                                 return locality_key(hs, *a.in) < locality_key(hs, *b.in);
                             });
        return v;
    };
    std::vector<fpg_kd_job> shuffled(jobs), twice;
    std::mt19937 rng(1);
    std::shuffle(shuffled.begin(), shuffled.end(), rng);
    for (const auto &j : jobs) {
        twice.push_back(j);
        twice.push_back(j);
    }
    const std::vector<fpg_kd_job> sorted_all = sorted(jobs.size()), sorted_512 = sorted(512);
    const std::vector<fpg_kd_job> *sets[] = {&jobs, &shuffled, &sorted_all, &sorted_512, &twice};
    double best[5] = {1e9, 1e9, 1e9, 1e9, 1e9};
    for (int rep = 0; rep < reps; ++rep)
        for (int k = 0; k < 5; ++k) {
            const double c0 = cpu_now();
            fpg_kd_fast_run(sets[k]->data(), sets[k]->size());
            best[k] = std::min(best[k], cpu_now() - c0);
        }
    const double n = double(jobs.size());
    std::printf("%s %s: ns per ray: in order %.0f, shuffled %.0f, sorted %.0f, sorted in 512s %.0f, "
                "run again at once %.0f\n",
                name, pass, 1e9 * best[0] / n, 1e9 * best[1] / n, 1e9 * best[2] / n,
                1e9 * best[3] / n, 1e9 * (best[4] - best[0]) / n);
#if defined(__x86_64__)
    auto flush = [](const void *p, size_t bytes) {
        for (size_t o = 0; o < bytes; o += 64)
            __builtin_ia32_clflush(static_cast<const char *>(p) + o);
        __builtin_ia32_mfence();
    };
    const auto flush_nodes = [&] { flush(hs.nodes, hs.nnodes * sizeof(*hs.nodes)); };
    const auto flush_leaves = [&] {
        flush(hs.tris, hs.ntris * sizeof(*hs.tris));
        flush(hs.refs, hs.nrefs * sizeof(*hs.refs));
    };
    using Clock = std::chrono::steady_clock;
    auto timed = [](const fpg_kd_job &j) {
        const auto t0 = Clock::now();
        fpg_kd_fast_run(&j, 1);
        return std::chrono::duration<double>(Clock::now() - t0).count();
    };
    const size_t N = std::min<size_t>(300, jobs.size());
    double cold = 0, cold_again = 0, nodes = 0, leaves = 0, hot = 0, clock = 0;
    for (size_t i = 0; i < N; ++i) {
        const fpg_kd_job &j = jobs[(i * 7919) % jobs.size()];
        flush_nodes();
        flush_leaves();
        cold += timed(j);
        flush_nodes();
        flush_leaves();
        cold_again += timed(j);
        flush_nodes();
        nodes += timed(j);
        flush_leaves();
        leaves += timed(j);
        hot += timed(j);
        const auto t0 = Clock::now();
        clock += std::chrono::duration<double>(Clock::now() - t0).count();
    }
    std::printf("%s %s: ns per single ray (clock's own %.0f ns taken off) with the copy's lines "
                "flushed: all %.0f, all but run just before %.0f, nodes only %.0f, ids and "
                "triangles only %.0f, none %.0f\n",
                name, pass, 1e9 * clock / N, 1e9 * (cold - clock) / N,
                1e9 * (cold_again - clock) / N, 1e9 * (nodes - clock) / N,
                1e9 * (leaves - clock) / N, 1e9 * (hot - clock) / N);
#endif
}

bool same(const fpg_kd_result &a, const fpg_kd_result &b)
{
    return a.hit == b.hit && a.prim == b.prim && a.error == b.error && a.steps == b.steps &&
           std::memcmp(&a.t, &b.t, 4) == 0 && std::memcmp(&a.b1, &b.b1, 4) == 0 &&
           std::memcmp(&a.b2, &b.b2, 4) == 0;
}

int run(int argc, char **argv)
{
    int reps = 5;
    double fast_only = 0;
    bool stats = false, two = false, loc = false;
    std::string only, only_pass, rows_dir;
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--reps" && i + 1 < argc)
            reps = std::max(1, std::atoi(argv[++i]));
        else if (a == "--only" && i + 1 < argc)
            only = argv[++i];
        else if (a == "--pass" && i + 1 < argc)
            only_pass = argv[++i];
        else if (a == "--two-threads")
            two = true;
        else if (a == "--stats")
            stats = true;
        else if (a == "--locality")
            loc = true;
        else if (a == "--rows" && i + 1 < argc)
            rows_dir = argv[++i];
        else if (a == "--fast-only" && i + 1 < argc)
            fast_only = std::atof(argv[++i]);
        else
            throw std::runtime_error("usage: fpgray-kd-bench [--reps N] [--only bunny|sponza] "
                                     "[--pass primary|bounce] [--fast-only SECONDS] [--stats] "
                                     "[--two-threads] [--locality] [--rows BENCH_DIR]");
    }
    std::unique_ptr<fpgbench::BenchRows> rows;
    if (!rows_dir.empty())
        rows = std::make_unique<fpgbench::BenchRows>(rows_dir, "kdintersect-fast");
    std::printf("fast kdintersect alone (%s kernel), one thread, thread CPU time, best of %d; "
                "Mrays/s\n",
                fpg_kd_fast_isa(), reps);
    for (const char *name : {"stanford-bunny.obj", "sponza-dabrovic.obj"}) {
        if (!only.empty() && std::string(name).find(only) == std::string::npos)
            continue;
        const fpgray::Mesh mesh = fpgray::load_mesh(scene_path(name));
        const fpgray::CompiledScene cs = fpgray::compile_scene(mesh);
        fpg_chgscn scn;
        const std::vector<fpg_block> img = fpgtest::card_image(cs, 0, &scn);
        const fpg_ram ram{img.data(), img.size()};
        fpg_scene sc;
        fpg_scene_from_chgscn(&sc, &scn);
        std::unique_ptr<fpg_host_scene, void (*)(fpg_host_scene *)> hs(fpg_hs_build(&ram, &sc),
                                                                         fpg_hs_free);
        if (!hs)
            throw std::runtime_error(std::string(name) + ": no host-side copy");
        const EmbreeScene embree(mesh);
        const auto primary = camera_rays(scene_camera(name, mesh), 256, 256);
        const auto bounce = bounce_rays(mesh, primary, embree.intersect_all(primary), 3);
        for (int pass = 0; pass < 2; ++pass) {
            if (!only_pass.empty() && only_pass != (pass ? "bounce" : "primary"))
                continue;
            const auto &rays = pass ? bounce : primary;
            std::vector<inIntersectRay> in(rays.size());
            std::vector<fpg_kd_result> fast(rays.size()), ref(rays.size());
            std::vector<fpg_kd_job> jobs(rays.size());
            for (size_t i = 0; i < rays.size(); ++i) {
                in[i] = inIntersectRay{uint32_t(i), rays[i].o[0], rays[i].o[1], rays[i].o[2],
                                       rays[i].d[0], rays[i].d[1], rays[i].d[2], {rays[i].tmax}};
                jobs[i] = fpg_kd_job{hs.get(), &in[i], &fast[i], FPG_KD_NEAREST};
            }
            if (stats) {
                // the reference's operation trace: what a ray costs
                fpg_kd_trace tr{};
                fpg_kd_result res;
                size_t inner = 0, leaves = 0, tests = 0, repeats = 0, one = 0;
                std::unordered_set<uint32_t> seen;
                for (const auto &r : in) {
                    fpg_kd_intersect_traced(&ram, &sc, &r, FPG_KD_NEAREST, &res, &tr);
                    seen.clear();
                    for (size_t k = 0; k < tr.n; ++k) {
                        const fpg_kd_op &op = tr.ops[k];
                        inner += op.kind == FPG_KDOP_INNER;
                        leaves += op.kind == FPG_KDOP_LEAF;
                        one += op.kind == FPG_KDOP_LEAF && op.count == 1;
                        if (op.kind == FPG_KDOP_TRI) {
                            ++tests;
                            repeats += !seen.insert(op.index).second;
                        }
                    }
                }
                fpg_kd_trace_free(&tr);
                const double n = double(in.size());
                std::printf("%s %s: per ray %.1f inner nodes, %.1f leaves (%.1f of one "
                            "triangle), %.1f triangle tests of which %.1f repeat one the ray "
                            "tested before\n",
                            name, pass ? "bounce" : "primary", inner / n, leaves / n, one / n,
                            tests / n, repeats / n);
                continue;
            }
            if (loc) {
                locality(name, pass ? "bounce" : "primary", *hs, jobs, reps);
                continue;
            }
            if (two) {
                using Clock = std::chrono::steady_clock;
                double w1 = 1e9, w2 = 1e9;
                const size_t half = jobs.size() / 2;
                for (int rep = 0; rep < reps; ++rep) {
                    auto t0 = Clock::now();
                    fpg_kd_fast_run(jobs.data(), jobs.size());
                    w1 = std::min(w1, std::chrono::duration<double>(Clock::now() - t0).count());
                    t0 = Clock::now();
                    std::thread other([&] { fpg_kd_fast_run(jobs.data() + half, jobs.size() - half); });
                    fpg_kd_fast_run(jobs.data(), half);
                    other.join();
                    w2 = std::min(w2, std::chrono::duration<double>(Clock::now() - t0).count());
                }
                std::printf("%s %s: two plain threads %.2fx one (wall, best of %d: %.2f ms, %.2f ms)\n",
                            name, pass ? "bounce" : "primary", w1 / w2, reps, 1e3 * w1, 1e3 * w2);
                continue;
            }
            if (fast_only > 0) {
                const double c0 = cpu_now();
                size_t n = 0;
                while (cpu_now() - c0 < fast_only) {
                    fpg_kd_fast_run(jobs.data(), jobs.size());
                    n += jobs.size();
                }
                std::printf("%s %s: %.2f Mrays/s over %.1f s\n", name, pass ? "bounce" : "primary",
                            double(n) / (cpu_now() - c0) / 1e6, fast_only);
                continue;
            }
            double f = 0, r = 0, e = 0;
            for (int rep = 0; rep < reps; ++rep) {
                double c0 = cpu_now();
                fpg_kd_fast_run(jobs.data(), jobs.size());
                f = std::max(f, double(rays.size()) / (cpu_now() - c0));
                c0 = cpu_now();
                for (size_t i = 0; i < rays.size(); ++i)
                    fpg_kd_intersect(&ram, &sc, &in[i], FPG_KD_NEAREST, &ref[i]);
                r = std::max(r, double(rays.size()) / (cpu_now() - c0));
                c0 = cpu_now();
                volatile unsigned sink = 0;
                for (const auto &ray : rays)
                    sink = sink + embree.intersect(ray).prim;
                e = std::max(e, double(rays.size()) / (cpu_now() - c0));
            }
            size_t diff = 0;
            for (size_t i = 0; i < rays.size(); ++i)
                diff += !same(fast[i], ref[i]);
            std::printf("%-20s %-7s %6zu rays | fast %6.2f [%.2fx rtcIntersect1, %.2fx reference] | "
                        "reference %6.2f | rtcIntersect1 %6.2f | %zu answers differ\n",
                        name, pass ? "bounce" : "primary", rays.size(), f / 1e6, f / e, f / r,
                        r / 1e6, e / 1e6, diff);
            if (diff)
                throw std::runtime_error("the fast path answered differently from the reference");
            if (rows) {
                // issue 12 target 1's headline: the kernel alone, one thread
                const std::string what = std::string(name) + (pass ? " bounce" : " primary");
                const std::string metric = std::string("fast path alone Mrays/s (1 thread, ") +
                                           fpg_kd_fast_isa() + ", best of " +
                                           std::to_string(reps) + ")";
                rows->add({"kdintersect", what, metric, f / 1e6, "Mrays/s",
                           "embree rtcIntersect1", e / 1e6});
                rows->add({"kdintersect", what, metric, f / 1e6, "Mrays/s",
                           "model scalar reference", r / 1e6});
            }
        }
    }
    return 0;
}

}  // namespace

int main(int argc, char **argv)
{
    try {
        return run(argc, argv);
    } catch (const std::exception &e) {
        std::fprintf(stderr, "fpgray-kd-bench: %s\n", e.what());
        return 1;
    }
}
