// SPDX-License-Identifier: MIT
// fpgray-explore: design exploration on the card's clock. Sweeps hardware
// designs (thesis table 5.1 names or custom parameter sets) x rays per
// batch over a scene and its rays, the way the thesis' synthetic test
// program did on the FPGA (5.2) and Modelsim did for the designs that did
// not fit (5.3.3), and prints the thesis' tables: kr/s of kdintersect
// alone and with the PCIe interface, hit rates, latency, and the operation
// counts of one ray. Everything runs on the in-process timed card
// ("emu:design=..."), so the results are exactly the untimed card's.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>
#include <vector>

#include "cli.hpp"
#include "dump_io.hpp"
#include "fpgray/fpgray.hpp"
#include "fpgray/hw.h"
#include "pbrt_scene.hpp"
#include "plot.hpp"
#include "render_threads.hpp"

using namespace fpgex;

namespace {

const char kUsage[] =
    "usage: fpgray-explore --mesh FILE --rays FILE [options]\n"
    "Sweep card designs x rays per batch on the cycle model (docs/timing.md).\n\n"
    "  --mesh FILE        OBJ, PLY, OFF, a dump's mesh.bin, or a pbrt-v3 scene\n"
    "                     (.pbrt: its triangle meshes, flattened)\n"
    "  --rays FILE        rays (DUMP-FORMAT .rays)\n"
    "  --designs LIST     designs separated by ';' or ',' (table 5.1 names;\n"
    "                     'custom,key=value,...' as one item with ';' between\n"
    "                     items), default 1ILs,2Is\n"
    "  --sweep LIST       rays per batch, default 1,8,64,128,256,512,1024\n"
    "  --batches N        batches per point (default 100)\n"
    "  --stride N         first ray of a batch = previous first + N (default 1,\n"
    "                     the thesis' overlapping batches; 0 = the batch size)\n"
    "  --csv FILE         one row per design and batch size\n"
    "  --plot FILE.png    kr/s plot; FILE-pcie.png and FILE-hit.png beside it\n"
    "  --ray N            operation counts of ray N of a batch of the largest size\n"
    "  --render-threads T the rays of a one-thread pbrt-fpgray dump in the order\n"
    "                     T pbrt render threads would ask them (docs/timing.md;\n"
    "                     1: the dump's order)\n"
    "  --tiles FILE       the dump's tile marks (default: tiles.txt beside --rays)\n"
    "  --save-mesh FILE   write the (flattened) mesh as RTMESH1 and stop\n"
    "  --quiet\n"
    "  --help\n";

uint64_t to_u64(const Cli &cli, const char *s)
{
    char *end = nullptr;
    const unsigned long long v = std::strtoull(s, &end, 10);
    if (!*s || *end || *s == '-')
        cli.die(std::string("not a number: ") + s);
    return v;
}

struct Row {
    std::string design;
    size_t batch = 0;
    double kd_krs = 0, pcie_krs = 0, out_krs = 0;
    double hit = 0, latency = 0, cache_lat = 0, ram_lat = 0;
    // the hit-rate register read after every batch past the first tenth:
    // its mean and 10th / 90th percentiles (the thesis' figure is one such
    // reading, after its run)
    double hit_mean = 0, hit_p10 = 0, hit_p90 = 0;
    // kdintersect's kr/s over the last batches that hold the last 2048 rays
    // (the thesis' "s" registers average "the last 2048 rays", 5.3.2)
    double kd_krs_last = 0;
    uint32_t in_flight = 0;
    uint32_t overflows = 0;  // requests beyond a stalling buffer (data lost on the card)
};

std::vector<std::string> split_designs(const std::string &s)
{
    // ';' separates items when present, else ',' (names only)
    std::vector<std::string> out;
    const char sep = s.find(';') != std::string::npos ? ';' : ',';
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, sep))
        if (!item.empty())
            out.push_back(item);
    return out;
}

const unsigned char kPalette[][3] = {{31, 119, 180}, {255, 127, 14}, {44, 160, 44},
                                     {214, 39, 40},  {148, 103, 189}, {140, 86, 75},
                                     {227, 119, 194}, {127, 127, 127}, {188, 189, 34},
                                     {23, 190, 207}};

void plot(const std::string &path, const std::string &title, const std::string &ylabel,
          const std::vector<std::string> &designs, const std::vector<Row> &rows,
          double Row::*field)
{
    std::vector<Series> series;
    for (size_t d = 0; d < designs.size(); ++d) {
        Series s;
        s.label = designs[d];
        for (int k = 0; k < 3; ++k)
            s.rgb[k] = kPalette[d % 10][k];
        for (const Row &r : rows)
            if (r.design == designs[d]) {
                s.x.push_back(double(r.batch));
                s.y.push_back(r.*field);
            }
        series.push_back(s);
    }
    plot_png(path, title, "rays per batch", ylabel, series);
}

// CPU time of this thread: the card runs on it (threads=1), so this is
// the simulation's cost on one core whatever else the machine does
double thread_cpu_seconds()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

std::string with_suffix(const std::string &png, const std::string &suffix)
{
    const size_t dot = png.rfind('.');
    return (dot == std::string::npos ? png : png.substr(0, dot)) + suffix + ".png";
}

}  // namespace

int main(int argc, char **argv)
{
    std::string mesh_file, rays_file, csv, plot_file, save_mesh, tiles_file;
    unsigned render_threads = 0;
    std::string designs_arg = "1ILs,2Is";
    std::vector<size_t> sweep;
    uint64_t nbatches = 100, stride = 1;
    long chosen_ray = -1;
    bool quiet = false;
    Cli cli(argc, argv, "fpgray-explore", kUsage, 2);
    while (cli.next()) {
        if (cli.is("--mesh"))
            mesh_file = cli.value();
        else if (cli.is("--rays"))
            rays_file = cli.value();
        else if (cli.is("--designs"))
            designs_arg = cli.value();
        else if (cli.is("--sweep")) {
            std::stringstream ss(cli.value());
            std::string item;
            while (std::getline(ss, item, ','))
                sweep.push_back(size_t(to_u64(cli, item.c_str())));
        } else if (cli.is("--batches"))
            nbatches = std::max<uint64_t>(1, to_u64(cli, cli.value()));
        else if (cli.is("--stride"))
            stride = to_u64(cli, cli.value());
        else if (cli.is("--csv"))
            csv = cli.value();
        else if (cli.is("--plot"))
            plot_file = cli.value();
        else if (cli.is("--ray"))
            chosen_ray = long(to_u64(cli, cli.value()));
        else if (cli.is("--render-threads")) {
            const uint64_t t = to_u64(cli, cli.value());
            if (t < 1 || t > 4096)
                cli.die("--render-threads must be 1 .. 4096");
            render_threads = unsigned(t);
        } else if (cli.is("--tiles"))
            tiles_file = cli.value();
        else if (cli.is("--save-mesh"))
            save_mesh = cli.value();
        else if (cli.is("--quiet"))
            quiet = true;
        else
            cli.unknown();
    }
    if (mesh_file.empty() || (rays_file.empty() && save_mesh.empty()))
        cli.die("--mesh and --rays are required (see --help)");
    if (sweep.empty())
        sweep = {1, 8, 64, 128, 256, 512, 1024};
    for (size_t b : sweep)
        if (b < 1 || b > 1000000)
            cli.die("rays per batch must be 1 .. 1000000");
    const std::vector<std::string> designs = split_designs(designs_arg);
    if (designs.empty())
        cli.die("--designs is empty");

    try {
        fpgray::Mesh mesh;
        const bool is_pbrt = mesh_file.size() > 5 &&
                             mesh_file.compare(mesh_file.size() - 5, 5, ".pbrt") == 0;
        if (is_pbrt) {
            PbrtScene ps = load_pbrt_scene(mesh_file);
            mesh = std::move(ps.mesh);
            if (!quiet)
                std::printf("%s: %zu triangles in %zu shapes; camera eye %g,%g,%g look %g,%g,%g "
                            "fov %g\n",
                            mesh_file.c_str(), mesh.triangle_count(), ps.shapes, ps.eye[0],
                            ps.eye[1], ps.eye[2], ps.look[0], ps.look[1], ps.look[2], ps.fov);
        } else {
            mesh = fpgray::load_mesh(mesh_file);
        }
        if (!save_mesh.empty()) {
            fpgray::save_mesh_bin(mesh, save_mesh);
            return 0;
        }
        RayFile rf = read_rays(rays_file);
        if (rf.records.empty())
            cli.die(rays_file + ": has no rays");
        if (render_threads > 1) {  // one thread: the dump's own order
            if (tiles_file.empty()) {
                const size_t slash = rays_file.rfind('/');
                tiles_file = (slash == std::string::npos ? std::string()
                                                         : rays_file.substr(0, slash + 1)) +
                             "tiles.txt";
            }
            const std::vector<size_t> order = render_thread_order(
                read_tile_starts(tiles_file, rf.records.size()), rf.records.size(),
                render_threads);
            std::vector<DumpRecord> reordered;
            reordered.reserve(order.size());
            for (size_t i : order)
                reordered.push_back(rf.records[i]);
            rf.records = std::move(reordered);
            if (!quiet)
                std::printf("rays in the order of %u render threads (tiles: %s)\n",
                            render_threads, tiles_file.c_str());
        }
        const size_t n = rf.records.size();
        const size_t bmax = *std::max_element(sweep.begin(), sweep.end());
        // the rays twice over, so that a batch starting anywhere is contiguous
        const std::vector<fpgray::Ray> rays = wrapped_rays(rf, bmax);
        const auto t0 = std::chrono::steady_clock::now();
        const fpgray::CompiledScene compiled = fpgray::compile_scene(mesh);
        if (!quiet)
            std::printf("scene: %zu triangles, %zu nodes, depth %d (built in %.1f s); %zu rays\n",
                        mesh.triangle_count(), compiled.stats().nodes, compiled.stats().depth,
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                            .count(),
                        n);

        std::vector<Row> rows;
        std::vector<fpgray::Hit> hits(bmax);
        double sim_seconds = 0;
        uint64_t sim_rays = 0;
        if (!quiet)
            std::printf("\n%-12s %8s %12s %12s %10s %12s %10s %20s\n", "design", "rays/b",
                        "kr/s kdint", "kr/s +PCIe", "hit %", "latency", "overflows",
                        "hit % mean (p10-p90)");
        for (const std::string &design : designs) {
            for (size_t b : sweep) {
                // a fresh card per point, as a freshly configured FPGA; the
                // statistics hardware does not change the timing (thesis
                // 5.2: 1I and 1Is deliver exactly the same throughput), so
                // the simulator always has it
                fpgray::Device dev("emu:threads=1,design=" + design + ",stats=1");
                // the library keeps an in-process card for the process'
                // life and hands it to every Device of the same spec: a
                // reset makes it fresh (caches, statistics, the DDR3's
                // rows and refresh phase)
                dev.reset();
                fpgray::Scene scene = dev.upload(compiled);
                uint64_t tr = 0;
                std::vector<double> hit_readings;
                std::vector<uint64_t> kd_cycles;  // kdintersect's cycles, batch by batch
                const uint64_t step = stride ? stride : b;
                const double s0 = thread_cpu_seconds();
                for (uint64_t k = 0; k < nbatches; ++k) {
                    const size_t first = size_t((k * step) % n);
                    dev.intersect(scene, &rays[first], hits.data(), b);
                    kd_cycles.push_back(dev.read_register(FPG_REG_TM_LAST_KD));
                    tr += dev.read_register(FPG_REG_TM_LAST_CYCLES);
                    if (k >= nbatches / 10)
                        hit_readings.push_back(dev.read_register(FPG_REG_TM_HIT_AVG) / 100.0);
                }
                sim_seconds += thread_cpu_seconds() - s0;
                sim_rays += nbatches * b;
                const fpgray::CardStats s = dev.stats();
                Row r;
                r.design = design;
                r.batch = b;
                // 100 MHz: cycles -> kr/s
                const uint64_t kd =
                    std::accumulate(kd_cycles.begin(), kd_cycles.end(), uint64_t(0));
                r.kd_krs = kd ? double(nbatches * b) / double(kd) * 1e5 : 0;
                r.pcie_krs = tr ? double(nbatches * b) / double(tr) * 1e5 : 0;
                r.hit = s.hit_rate_pct;
                {
                    const size_t last = std::min(kd_cycles.size(), (2048 + b - 1) / b);
                    uint64_t c = 0;
                    for (size_t i = kd_cycles.size() - last; i < kd_cycles.size(); ++i)
                        c += kd_cycles[i];
                    r.kd_krs_last = c ? double(last * b) / double(c) * 1e5 : 0;
                }
                if (!hit_readings.empty()) {
                    double sum = 0;
                    for (double h : hit_readings)
                        sum += h;
                    r.hit_mean = sum / double(hit_readings.size());
                    std::sort(hit_readings.begin(), hit_readings.end());
                    r.hit_p10 = hit_readings[(hit_readings.size() - 1) / 10];
                    r.hit_p90 = hit_readings[(hit_readings.size() - 1) * 9 / 10];
                }
                r.latency = s.raw_latency;
                r.cache_lat = s.cache_latency;
                r.ram_lat = s.ram_latency;
                r.in_flight = s.max_in_flight;
                r.overflows = dev.read_register(FPG_REG_TM_OVERFLOWS);
                rows.push_back(r);
                if (!quiet)
                    std::printf("%-12s %8zu %12.1f %12.1f %10.1f %12.1f %10u %8.1f (%4.1f-%4.1f)\n",
                                design.c_str(), b, r.kd_krs, r.pcie_krs, r.hit, r.latency,
                                r.overflows, r.hit_mean, r.hit_p10, r.hit_p90);
            }
        }
        std::printf("simulated %llu rays in %.2f s of CPU time: %.0f rays/s on one core "
                "(traversal and card protocol included)\n",
                    (unsigned long long)sim_rays, sim_seconds,
                    sim_seconds > 0 ? double(sim_rays) / sim_seconds : 0.0);

        if (!csv.empty()) {
            std::ofstream f(csv);
            if (!f)
                cli.die("cannot write " + csv);
            f << "design,rays_per_batch,krays_per_s_kdintersect,krays_per_s_with_pcie,"
                 "hit_rate_pct,avg_latency_cycles,cache_latency_cycles,ram_latency_cycles,"
                 "max_rays_in_flight,overflows,hit_rate_mean_pct,hit_rate_p10_pct,"
                 "hit_rate_p90_pct,krays_per_s_kdintersect_last_2048\n";
            for (const Row &r : rows)
                f << '"' << r.design << "\"," << r.batch << ',' << r.kd_krs << ',' << r.pcie_krs
                  << ',' << r.hit << ',' << r.latency << ',' << r.cache_lat << ',' << r.ram_lat
                  << ',' << r.in_flight << ',' << r.overflows << ',' << r.hit_mean << ','
                  << r.hit_p10 << ',' << r.hit_p90 << ',' << r.kd_krs_last << '\n';
            if (!f)
                cli.die("cannot write " + csv);
        }
        if (!plot_file.empty()) {
            plot(plot_file, "kdintersect alone (cycle model)", "kr/s", designs, rows,
                 &Row::kd_krs);
            plot(with_suffix(plot_file, "-pcie"), "with the PCIe interface (cycle model)", "kr/s",
                 designs, rows, &Row::pcie_krs);
            plot(with_suffix(plot_file, "-hit"), "cache hit rate, last 2048 requests",
                 "hit rate %", designs, rows, &Row::hit);
        }
        if (chosen_ray >= 0) {
            const size_t b = std::max(bmax, size_t(chosen_ray) + 1);
            if (b > rays.size())
                cli.die("--ray is beyond the rays");
            std::printf("\nray %ld in a batch of %zu rays (thesis 5.3.4):\n", chosen_ray, b);
            std::printf("%-12s %6s %6s %6s %6s %6s %6s %6s %9s\n", "design", "t", "i", "nf", "nfp",
                        "pf", "l", "c", "latency");
            std::vector<fpgray::Hit> h(b);
            for (const std::string &design : designs) {
                fpgray::Device dev("emu:threads=1,design=" + design + ",stats=1");
                dev.reset();
                fpgray::Scene scene = dev.upload(compiled);
                dev.intersect(scene, rays.data(), h.data(), b);
                const fpgray::RayOperations o = dev.ray_operations(uint32_t(chosen_ray));
                std::printf("%-12s %6u %6u %6u %6u %6u %6u %6u %9u\n", design.c_str(), o.t, o.i,
                            o.nf, o.nfp, o.pf, o.l, o.c, o.latency);
            }
        }
    } catch (const std::exception &e) {
        cli.die(e.what());
    }
    return 0;
}
