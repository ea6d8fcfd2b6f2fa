// SPDX-License-Identifier: MIT
// make bench: the speed of the cycle model itself (emulator/core/timing_*),
// in rays per second of one core's CPU time, on sponza's diffuse bounce
// rays (the yardstick: at least 50,000 rays/s on a 1I design), and
// on the bigger designs. The functional traversal that records the traces
// runs once before and is not counted; fpgray-explore prints the figure
// with traversal and the card protocol included.
#include <time.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>

#include <cstdio>
#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "bench_rows.hpp"
#include "card_image.hpp"
#include "fpgray/fpgray.hpp"
#include "kdintersect.h"
#include "rays.hpp"
#include "scenes.hpp"
#include "timing_design.h"
#include "timing_model.h"

namespace {

double cpu_seconds()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

std::string load_average()
{
    std::ifstream f("/proc/loadavg");
    std::string a, b, c;
    f >> a >> b >> c;
    return a + " " + b + " " + c;
}

}  // namespace

// usage: fpgray-timing-bench [BENCH_DIR [runs]]: with BENCH_DIR, the rows
// of make bench's summary (group "timing"); the fastest of `runs` (5)
int main(int argc, char **argv)
{
    const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
    std::unique_ptr<fpgbench::BenchRows> bench;
    if (argc > 1)
        bench = std::make_unique<fpgbench::BenchRows>(argv[1], "timing");
    const std::string name = "sponza-dabrovic.obj";
    const fpgray::Mesh mesh = fpgray::load_mesh(fpgtest::scene_path(name));
    const fpgray::CompiledScene cs = fpgray::compile_scene(mesh);
    fpg_chgscn scn{};
    const uint32_t first = 1;
    std::vector<fpg_block> lines = fpgtest::card_image(cs, first, &scn);
    std::vector<fpg_block> ram(first + lines.size());
    std::memset(ram.data(), 0, ram.size() * sizeof(fpg_block));
    std::memcpy(&ram[first], lines.data(), lines.size() * sizeof(fpg_block));
    const fpg_ram r{ram.data(), ram.size()};
    fpg_scene sc{};
    fpg_scene_from_chgscn(&sc, &scn);

    auto trace = [&](const std::vector<fpgtest::TestRay> &rays, std::vector<fpg_kd_trace> &tr,
                     std::vector<fpgtest::RefHit> *hits) {
        tr.assign(rays.size(), fpg_kd_trace{});
        if (hits)
            hits->resize(rays.size());
        for (size_t i = 0; i < rays.size(); ++i) {
            inIntersectRay in{};
            in.ox = rays[i].o[0];
            in.oy = rays[i].o[1];
            in.oz = rays[i].o[2];
            in.dx = rays[i].d[0];
            in.dy = rays[i].d[1];
            in.dz = rays[i].d[2];
            in.rtmax = rays[i].tmax;
            fpg_kd_result res;
            fpg_kd_intersect_traced(&r, &sc, &in, FPG_KD_NEAREST, &res, &tr[i]);
            if (hits) {
                (*hits)[i].hit = res.hit != 0;
                (*hits)[i].t = res.t;
                (*hits)[i].prim = res.prim;
            }
        }
    };
    const auto primary = fpgtest::camera_rays(fpgtest::scene_camera(name, mesh), 128, 128);
    std::vector<fpg_kd_trace> ptr, tr;
    std::vector<fpgtest::RefHit> hits;
    trace(primary, ptr, &hits);
    const auto bounce = fpgtest::bounce_rays(mesh, primary, hits, 1);
    trace(bounce, tr, nullptr);
    std::vector<fpg_tm_ray> rays(tr.size());
    size_t ops = 0;
    for (size_t i = 0; i < tr.size(); ++i) {
        rays[i] = {tr[i].ops, uint32_t(tr[i].n), 0, sc.node_base, sc.prim_base, sc.primidx_base};
        ops += tr[i].n;
    }
    std::printf("cycle model speed: sponza, %zu bounce rays, %.1f operations a ray\n", rays.size(),
                double(ops) / double(rays.size()));
    std::printf("fastest of %d runs, one thread, CPU time; load average %s\n", runs,
                load_average().c_str());
    std::printf("%-8s %10s %14s %14s\n", "design", "rays/b", "card kr/s", "sim rays/s");
    // "1I,ram=0": the fixed-latency RAM of the thesis' simulations, side by
    // side, to show what the DDR3 model costs in simulation speed
    for (const char *spec : {"1I", "1I,ram=0", "2Is", "4I", "8I2"}) {
        fpg_design d;
        fpg_design_parse(spec, &d, nullptr, 0);
        const size_t b = 1024;
        uint64_t cycles = 0, n = 0;
        double dt = 1e300;
        fpg_timing *t = nullptr;
        for (int run = 0; run < runs; ++run) {
            // a fresh card each run: every run simulates the same cycles
            fpg_timing_free(t);
            t = fpg_timing_new(&d);
            cycles = n = 0;
            const double t0 = cpu_seconds();
            for (size_t k = 0; k + b <= rays.size(); k += b) {
                fpg_tm_batch res;
                fpg_timing_run(t, &rays[k], b, nullptr, nullptr, &res);
                cycles += res.last_done - res.first_enter;
                n += b;
            }
            dt = std::min(dt, cpu_seconds() - t0);
        }
        fpg_tm_stats st;
        fpg_timing_stats(t, &st);
        const double nlines = double(st.ram_row_hits + st.ram_row_misses + st.ram_row_conflicts);
        std::printf("%-8s %10zu %14.1f %14.0f", spec, b, double(n) / double(cycles) * 1e5,
                    double(n) / dt);
        if (nlines > 0)
            std::printf("   DDR3 lines: %.1f%% row hits, %.1f%% closed rows, %.1f%% conflicts, "
                        "%llu refreshes",
                        100.0 * double(st.ram_row_hits) / nlines,
                        100.0 * double(st.ram_row_misses) / nlines,
                        100.0 * double(st.ram_row_conflicts) / nlines,
                        (unsigned long long)st.ram_refreshes);
        std::printf("\n");
        if (bench) {
            // the CSV has no quoting: a spec's commas become spaces
            std::string label = std::string("sponza bounce ") + spec + " 1024 rays/batch";
            std::replace(label.begin(), label.end(), ',', ' ');
            bench->add({"timing", label, "simulated rays/s", double(n) / dt, "rays/s",
                        "issue 9 goal", 50000.0});
            bench->add({"timing", label, "card krays/s (kdintersect)", double(n) / double(cycles) * 1e5,
                        "kr/s", "", 0});
        }
        fpg_timing_free(t);
    }
    for (auto &x : ptr)
        fpg_kd_trace_free(&x);
    for (auto &x : tr)
        fpg_kd_trace_free(&x);
    return 0;
}
