// SPDX-License-Identifier: MIT
// make bench, issue 12 target 4: the SAH k-d tree build of compile_scene on
// bunny, sponza and pbrt-v3's bathroom, side by side in one run with
//  - Embree 3's high-quality build (RTC_BUILD_QUALITY_HIGH, rtcCommitScene:
//    tests/support/embree_oracle.cpp), one thread each and two each;
//  - the builder before issue 12 (tests/api/reference_kdtree_builder.cpp);
//  - itself on two threads.
// Each figure is the fastest of a few runs, the runs of all builders
// interleaved so that the machine's load hits them alike. Every build's tree
// is checked against the old builder's before its time counts.
//
// usage: fpgray-builder-bench BENCH_DIR [runs]
//        fpgray-builder-bench --build MESH THREADS REPEATS
// The second form only builds MESH (bunny, sponza or bathroom) with the
// builder, REPEATS times: a workload for perf record, nothing else in it.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>

#include "bench_rows.hpp"
#include "embree_oracle.hpp"
#include "fpgray/scene.hpp"
#include "pbrt_scene.hpp"
#include "reference_kdtree_builder.hpp"
#include "scenes.hpp"

namespace {

using Clock = std::chrono::steady_clock;

// Wall-clock and CPU seconds of the process (all its threads). On a loaded
// machine a one-thread build's CPU time is the steadier figure: the wait for
// a core is in the wall-clock time only.
struct Times {
    double wall = 1e30, cpu = 1e30;
};

double cpu_now()
{
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

void time_min(Times &best, const std::function<void()> &f)
{
    const double c0 = cpu_now();
    const auto t0 = Clock::now();
    f();
    best.wall = std::min(best.wall, std::chrono::duration<double>(Clock::now() - t0).count());
    best.cpu = std::min(best.cpu, cpu_now() - c0);
}

fpgray::CompiledScene build_with_threads(const fpgray::Mesh &mesh, int threads)
{
    setenv("FPGRAY_BUILD_THREADS", std::to_string(threads).c_str(), 1);
    return fpgray::compile_scene(mesh);
}

void check_same(const fpgray::CompiledScene &cs, const fpgtest::ReferenceTree &ref,
                const std::string &what)
{
    const bool same =
        cs.nodes().size() == ref.nodes.size() && cs.prim_indices() == ref.prim_indices &&
        std::memcmp(cs.nodes().data(), ref.nodes.data(), ref.nodes.size() * sizeof(fpg_node)) == 0;
    if (!same)
        throw std::runtime_error(what + ": the tree differs from the old builder's");
}

// the machine's load when a figure was taken (other jobs inflate absolute times)
std::string load_average()
{
    std::ifstream f("/proc/loadavg");
    std::string one, five, fifteen;
    f >> one >> five >> fifteen;
    return one + " " + five + " " + fifteen;
}

struct Case {
    std::string name;
    fpgray::Mesh mesh;
};

}  // namespace

namespace {

fpgray::Mesh load_case(const std::string &name)
{
    if (name == "bunny")
        return fpgray::load_mesh(fpgtest::scene_path("stanford-bunny.obj"));
    if (name == "sponza")
        return fpgray::load_mesh(fpgtest::scene_path("sponza-dabrovic.obj"));
    if (name == "bathroom")
        return fpgex::load_pbrt_scene(fpgtest::scene_path("pbrt-v3/bathroom/bathroom.pbrt")).mesh;
    throw std::runtime_error(name + ": not one of bunny, sponza, bathroom");
}

// --build MESH THREADS REPEATS: the builder alone, for a profiler
int build_only(const std::string &name, int threads, int repeats)
{
    const fpgray::Mesh mesh = load_case(name);
    Times t;
    size_t nodes = 0;
    for (int r = 0; r < repeats; ++r)
        time_min(t, [&] { nodes = build_with_threads(mesh, threads).nodes().size(); });
    std::printf("%s, %d thread(s): %zu nodes, fastest of %d: %.3f s wall, %.3f s CPU\n",
                name.c_str(), threads, nodes, repeats, t.wall, t.cpu);
    return 0;
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc == 5 && std::strcmp(argv[1], "--build") == 0) {
        try {
            return build_only(argv[2], std::max(1, std::atoi(argv[3])),
                              std::max(1, std::atoi(argv[4])));
        } catch (const std::exception &e) {
            std::fprintf(stderr, "fpgray-builder-bench: %s\n", e.what());
            return 1;
        }
    }
    if (argc < 2 || argv[1][0] == '-') {  // --help, or an option it does not have
        std::fprintf(stderr,
                     "usage: %s BENCH_DIR [runs]\n       %s --build bunny|sponza|bathroom "
                     "THREADS REPEATS\n",
                     argv[0], argv[0]);
        return 2;
    }
    const int runs = argc > 2 ? std::max(1, std::atoi(argv[2])) : 3;
    try {
        fpgbench::BenchRows rows(argv[1], "builder");
        std::vector<Case> cases;
        cases.push_back({"stanford-bunny", load_case("bunny")});
        cases.push_back({"sponza", load_case("sponza")});
        cases.push_back({"bathroom", load_case("bathroom")});
        std::printf("SAH k-d tree build, fastest of %d interleaved runs; seconds; load average "
                    "%s\n",
                    runs, load_average().c_str());
        std::printf("%-15s %9s | %9s %9s %9s | %9s %9s %9s | %7s %7s %7s %7s\n", "scene",
                    "triangles", "embree-hq", "old", "new", "embree 2t", "new 2t", "2t CPU",
                    "1t/em1", "2t/em2", "2t/em1", "old/new");
        std::printf("%-15s %9s | %29s | %19s %9s |\n", "", "", "CPU seconds, one thread each",
                    "wall s, two threads", "CPU s");
        for (const Case &c : cases) {
            Times embree, embree2, old, one, two;
            for (int r = 0; r < runs; ++r) {
                time_min(embree, [&] { fpgtest::EmbreeScene e(c.mesh); });
                time_min(embree2,
                         [&] { fpgtest::EmbreeScene e(c.mesh, RTC_BUILD_QUALITY_HIGH, 2); });
                fpgtest::ReferenceTree ref;
                time_min(old, [&] { ref = fpgtest::reference_kdtree(c.mesh); });
                fpgray::CompiledScene cs1, cs2;
                time_min(one, [&] { cs1 = build_with_threads(c.mesh, 1); });
                time_min(two, [&] { cs2 = build_with_threads(c.mesh, 2); });
                check_same(cs1, ref, c.name + ", one thread");
                check_same(cs2, ref, c.name + ", two threads");
            }
            std::printf("%-15s %9zu | %9.3f %9.3f %9.3f | %9.3f %9.3f %9.3f | %6.2fx %6.2fx %6.2fx "
                        "%6.2fx\n",
                        c.name.c_str(), c.mesh.triangle_count(), embree.cpu, old.cpu, one.cpu,
                        embree2.wall, two.wall, two.cpu, one.cpu / embree.cpu,
                        two.wall / embree2.wall, two.wall / embree.wall, old.cpu / one.cpu);
            // the ratios: build time over Embree's (target <= 2) on
            // one thread each, on two threads each, and the builder's two
            // against Embree's one; the old builder's time over the new one's
            rows.add({"sah-build", c.name, "build CPU time (1 thread)", one.cpu, "s",
                      "embree high-quality build (1 thread)", embree.cpu});
            rows.add({"sah-build", c.name, "build wall time (2 threads)", two.wall, "s",
                      "embree high-quality build (2 threads)", embree2.wall});
            rows.add({"sah-build", c.name, "build wall time (2 threads, Embree on 1)", two.wall, "s",
                      "embree high-quality build (1 thread)", embree.wall});
            rows.add({"sah-build", c.name, "old builder CPU time (ratio = speed-up)", old.cpu, "s",
                      "new builder (1 thread)", one.cpu});
            rows.add({"sah-build", c.name, "1-thread wall time (ratio = speed-up of 2 threads)",
                      one.wall, "s", "new builder (2 threads)", two.wall});
        }
        unsetenv("FPGRAY_BUILD_THREADS");
        std::printf("load average %s; ratios: build time / Embree's (1 or 2 threads each), "
                    "old / new\n",
                    load_average().c_str());
    } catch (const std::exception &e) {
        std::fprintf(stderr, "fpgray-builder-bench: %s\n", e.what());
        return 1;
    }
    return 0;
}
