// SPDX-License-Identifier: MIT
// fpgray-timing-ab: the cycle model of another revision (its timing_*.c,
// symbols renamed base_*, linked in by tests/bench/timing-ab.sh) against
// this build's, side by side in one process on sponza's bounce rays:
// every round runs base then new on a fresh card, and the fastest round of
// each counts. A machine that is busy for a while slows both alike, which
// two separate processes a few seconds apart do not see. It also checks
// that both give every ray the same enter/done/out cycles (a speed change
// must not change one cycle); exit 1 if not.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

#include "timing_bench_rays.hpp"
#include "timing_design.h"
#include "timing_model.h"

extern "C" {
// the base revision's model (same public header: timing-ab.sh checks)
struct fpg_timing *base_fpg_timing_new(const struct fpg_design *d);
void base_fpg_timing_free(struct fpg_timing *t);
int base_fpg_timing_run(struct fpg_timing *t, const struct fpg_tm_ray *rays, size_t n,
                        const uint64_t *arrive, struct fpg_tm_ray_time *times,
                        struct fpg_tm_batch *out);
}

namespace {

struct Model {
    fpg_timing *(*make)(const fpg_design *);
    void (*drop)(fpg_timing *);
    int (*run)(fpg_timing *, const fpg_tm_ray *, size_t, const uint64_t *, fpg_tm_ray_time *,
               fpg_tm_batch *);
};

// one pass over every ray at 1024 a batch on a fresh card: CPU seconds
double one_pass(const Model &m, const fpg_design &d, const std::vector<fpg_tm_ray> &rays,
                std::vector<fpg_tm_ray_time> &times)
{
    const size_t b = 1024;
    fpg_timing *t = m.make(&d);
    if (!t) {
        std::fprintf(stderr, "fpgray-timing-ab: the model refused the design\n");
        std::exit(2);
    }
    times.assign(rays.size(), fpg_tm_ray_time{});
    const double t0 = fpgbench::cpu_seconds();
    for (size_t k = 0; k + b <= rays.size(); k += b) {
        fpg_tm_batch res;
        if (m.run(t, &rays[k], b, nullptr, &times[k], &res)) {
            std::fprintf(stderr, "fpgray-timing-ab: out of memory\n");
            std::exit(2);
        }
    }
    const double dt = fpgbench::cpu_seconds() - t0;
    m.drop(t);
    return dt;
}

}  // namespace

// usage: fpgray-timing-ab [rounds (5)]
int main(int argc, char **argv)
{
    const int rounds = argc > 1 ? std::max(1, std::atoi(argv[1])) : 5;
    const Model base{base_fpg_timing_new, base_fpg_timing_free, base_fpg_timing_run};
    const Model next{fpg_timing_new, fpg_timing_free, fpg_timing_run};
    const fpgbench::SponzaBounceTraces traces;
    const std::vector<fpg_tm_ray> &rays = traces.rays();
    int differ = 0;

    std::printf("cycle model, base against this build: sponza, %zu bounce rays, 1024 a batch, "
                "fastest of %d rounds (base, new in turn), one thread, CPU time\n",
                rays.size(), rounds);
    std::printf("load average before: %s\n", fpgbench::load_average().c_str());
    std::printf("%-9s %12s %12s %9s  %s\n", "design", "base rays/s", "new rays/s", "new/base",
                "cycles");
    for (const char *spec : {"1I", "1I,ram=0", "2Is", "4I", "8I2"}) {
        fpg_design d;
        if (fpg_design_parse(spec, &d, nullptr, 0)) {
            std::fprintf(stderr, "fpgray-timing-ab: bad design %s\n", spec);
            return 2;
        }
        double best[2] = {1e300, 1e300};
        std::vector<fpg_tm_ray_time> times[2];
        for (int r = 0; r < rounds; ++r) {
            best[0] = std::min(best[0], one_pass(base, d, rays, times[0]));
            best[1] = std::min(best[1], one_pass(next, d, rays, times[1]));
        }
        const bool same = std::memcmp(times[0].data(), times[1].data(),
                                      times[0].size() * sizeof(fpg_tm_ray_time)) == 0;
        differ |= !same;
        std::printf("%-9s %12.0f %12.0f %9.3f  %s\n", spec, double(rays.size()) / best[0],
                    double(rays.size()) / best[1], best[0] / best[1],
                    same ? "the same" : "DIFFER");
    }
    std::printf("load average after: %s\n", fpgbench::load_average().c_str());
    return differ ? 1 : 0;
}
