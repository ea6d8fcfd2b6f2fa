// SPDX-License-Identifier: MIT
// make bench: the speed of the cycle model itself (emulator/core/timing_*),
// in rays per second of one core's CPU time, on sponza's diffuse bounce
// rays (the yardstick: at least 50,000 rays/s on a 1I design), and
// on the bigger designs. The functional traversal that records the traces
// runs once before and is not counted; fpgray-explore prints the figure
// with traversal and the card protocol included.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include "bench_rows.hpp"
#include "timing_bench_rays.hpp"
#include "timing_design.h"
#include "timing_model.h"

using fpgbench::cpu_seconds;
using fpgbench::load_average;

// usage: fpgray-timing-bench [BENCH_DIR [runs]]: with BENCH_DIR, the rows
// of make bench's summary (group "timing"); the fastest of `runs` (5)
int main(int argc, char **argv)
{
    const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 5;
    std::unique_ptr<fpgbench::BenchRows> bench;
    if (argc > 1)
        bench = std::make_unique<fpgbench::BenchRows>(argv[1], "timing");
    const fpgbench::SponzaBounceTraces traces;
    const std::vector<fpg_tm_ray> &rays = traces.rays();
    std::printf("cycle model speed: sponza, %zu bounce rays, %.1f operations a ray\n", rays.size(),
                traces.ops_per_ray());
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
    return 0;
}
