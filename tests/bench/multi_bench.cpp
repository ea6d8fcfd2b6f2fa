// SPDX-License-Identifier: MIT
// fpgray-multi-bench ONE GROUP [BENCH_DIR|- [WHERE]]: issue 12 target 5, a
// Device over several cards against one of its cards, on the same bounce
// rays of bunny and sponza, measured in turns in one run (the best of
// several rounds each, so that a burst of load from other jobs hits both
// alike). Checks that the group's every hit equals the one card's bit for
// bit (exit 1 otherwise). Writes make bench rows to BENCH_DIR/rows/multi-
// WHERE.csv; with "-" or without BENCH_DIR (in the guest) prints each row
// as a line "BENCH-ROW <csv>" for the host to collect. WHERE names the
// case ("in-process", "guest").
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "bench_rows.hpp"
#include "embree_oracle.hpp"
#include "fpgray/fpgray.hpp"
#include "rays.hpp"
#include "scenes.hpp"

using namespace fpgtest;

namespace {

double cpu_seconds()
{
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + double(ts.tv_nsec) * 1e-9;
}

// Wall and CPU seconds (every thread of the process) of one call.
struct Took {
    double wall = 1e30, cpu = 1e30;
};

Took took(fpgray::Device &dev, const fpgray::Scene &s, const std::vector<fpgray::Ray> &r,
          std::vector<fpgray::Hit> &h)
{
    const double c0 = cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    dev.intersect(s, r.data(), h.data(), r.size());
    Took t;
    t.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    t.cpu = cpu_seconds() - c0;
    return t;
}

bool identical(const std::vector<fpgray::Hit> &a, const std::vector<fpgray::Hit> &b)
{
    for (size_t i = 0; i < a.size(); ++i)
        if (a[i].prim_id != b[i].prim_id || a[i].error != b[i].error ||
            std::memcmp(&a[i].t, &b[i].t, 4) || std::memcmp(&a[i].u, &b[i].u, 8))
            return false;
    return true;
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc < 3) {
        std::fprintf(stderr, "usage: fpgray-multi-bench ONE GROUP [BENCH_DIR [WHERE]]\n"
                             "  e.g. fpgray-multi-bench emu:threads=1 "
                             "emu:card=0,threads=1+emu:card=1,threads=1 build/bench\n");
        return 2;
    }
    const std::string one_name = argv[1], group_name = argv[2];
    const char *bench_dir = argc > 3 && std::strcmp(argv[3], "-") ? argv[3] : nullptr;
    const std::string where = argc > 4 ? argv[4] : "in-process";
    const int res = std::getenv("FPGRAY_BENCH_RES") ? std::atoi(std::getenv("FPGRAY_BENCH_RES"))
                                                    : 256;
    // FPGRAY_BENCH_ROUNDS: more rounds where one round is short against the
    // host's scheduling noise (the guest: two QEMU device threads and two
    // TCG vCPUs on the host's cores)
    const int rounds = std::getenv("FPGRAY_BENCH_ROUNDS")
                           ? std::max(1, std::atoi(std::getenv("FPGRAY_BENCH_ROUNDS")))
                           : 5;
    try {
        std::unique_ptr<fpgbench::BenchRows> rows;
        if (bench_dir)
            rows = std::make_unique<fpgbench::BenchRows>(bench_dir, "multi-" + where);
        fpgray::Device one(one_name), group(group_name);
        std::printf("multi-card (%s): %s against %s, %zu cards, best of %d rounds each\n",
                    where.c_str(), group_name.c_str(), one_name.c_str(), group.card_count(),
                    rounds);
        bool all_same = true;
        for (const char *name : {"stanford-bunny.obj", "sponza-dabrovic.obj"}) {
            fpgray::Mesh mesh = fpgray::load_mesh(scene_path(name));
            EmbreeScene embree(mesh);
            auto primary = camera_rays(scene_camera(name, mesh), res, res);
            auto bounce = bounce_rays(mesh, primary, embree.intersect_all(primary), 5);
            std::vector<fpgray::Ray> rays(bounce.size());
            for (size_t i = 0; i < rays.size(); ++i) {
                std::memcpy(rays[i].org, bounce[i].o, 12);
                std::memcpy(rays[i].dir, bounce[i].d, 12);
                rays[i].tmax = bounce[i].tmax;
            }
            fpgray::Scene s1 = one.upload(mesh), sg = group.upload(mesh);
            std::vector<fpgray::Hit> h1(rays.size()), hg(rays.size());
            Took t1, tg;
            for (int r = 0; r < rounds; ++r) {  // in turns: load hits both alike
                const Took a = took(one, s1, rays, h1), b = took(group, sg, rays, hg);
                if (a.wall < t1.wall)
                    t1 = a;
                if (b.wall < tg.wall)
                    tg = b;
            }
            const bool same = identical(h1, hg);
            all_same = all_same && same;
            const double n = double(rays.size());
            const double m1 = n / t1.wall / 1e6, mg = n / tg.wall / 1e6;
            const double c1 = n / t1.cpu / 1e6, cg = n / tg.cpu / 1e6;
            std::printf("  %-22s %8zu bounce rays: one card %8.3f Mrays/s, %zu cards %8.3f "
                        "Mrays/s: %.2fx; per CPU-second %.3f vs %.3f (%.2fx); cores busy "
                        "%.2f vs %.2f; results %s\n",
                        name, rays.size(), m1, group.card_count(), mg, mg / m1, c1, cg, cg / c1,
                        t1.cpu / t1.wall, tg.cpu / tg.wall, same ? "bit-identical" : "DIFFER");
            const std::string scene = std::string(name).substr(0, std::string(name).find('.')) +
                                      " bounce " + where + " " +
                                      std::to_string(group.card_count()) + " cards";
            const std::string base = "one card (" + one_name + ")";
            // CPU time says something only where the cards run in this
            // process (in the guest they run in QEMU's threads on the host)
            std::vector<fpgbench::BenchRow> list = {
                {"multi-card", scene, "Mrays/s", mg, "Mrays/s", base, m1}};
            if (one_name.rfind("emu", 0) == 0) {
                list.push_back({"multi-card", scene, "Mrays per CPU-second", cg, "Mrays/s", base, c1});
                list.push_back({"multi-card", scene, "cores busy (CPU s / wall s)", tg.cpu / tg.wall,
                                "cores", base, t1.cpu / t1.wall});
            }
            for (const fpgbench::BenchRow &row : list) {
                if (rows)
                    rows->add(row);
                else
                    std::printf("BENCH-ROW %s,%s,%s,%g,%s,%s,%g,%.4g\n", row.target.c_str(),
                                row.scene.c_str(), row.metric.c_str(), row.value,
                                row.unit.c_str(), row.baseline.c_str(), row.baseline_value,
                                row.value / row.baseline_value);
            }
        }
        return all_same ? 0 : 1;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "fpgray-multi-bench: %s\n", e.what());
        return 1;
    }
}
