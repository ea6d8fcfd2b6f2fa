// SPDX-License-Identifier: MIT
// fpgray-stack-bench DEVICE...: KdINT throughput per batch size on bunny
// and sponza secondary rays, each device on the same rays in one run, with
// ratios against the first device, and the one-ray call's own time (the
// thesis' pbrt-fpgray usage: issue 12's 50 us through driver and QEMU),
// best and median of single calls. Run in the guest by make bench with the
// in-process card and /dev/fpgray0 side by side.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "embree_oracle.hpp"
#include "fpgray/fpgray.hpp"
#include "rays.hpp"
#include "scenes.hpp"

using namespace fpgtest;

int main(int argc, char **argv)
{
    if (argc < 2) {
        std::fprintf(stderr, "usage: fpgray-stack-bench DEVICE...\n");
        return 2;
    }
    const size_t batches[] = {1, 16, 64, 256, 1024, 4096, 65536};
    for (const char *name : {"stanford-bunny.obj", "sponza-dabrovic.obj"}) {
        fpgray::Mesh mesh = fpgray::load_mesh(scene_path(name));
        EmbreeScene embree(mesh);
        auto primary = camera_rays(scene_camera(name, mesh), 128, 128);
        auto secondary = bounce_rays(mesh, primary, embree.intersect_all(primary), 3);
        std::vector<fpgray::Ray> rays(secondary.size());
        for (size_t i = 0; i < rays.size(); ++i) {
            std::memcpy(rays[i].org, secondary[i].o, 12);
            std::memcpy(rays[i].dir, secondary[i].d, 12);
            rays[i].tmax = secondary[i].tmax;
        }
        std::printf("\n%s, %zu secondary rays, KdINT Mrays/s [ratio to %s]\n", name, rays.size(),
                    argv[1]);
        std::printf("%-16s", "rays/batch");
        for (size_t b : batches)
            std::printf("%14zu", b);
        std::printf("\n");
        std::vector<double> first(sizeof(batches) / sizeof(batches[0]), 0);
        for (int d = 1; d < argc; ++d) {
            fpgray::Device dev(argv[d]);
            fpgray::Scene sc = dev.upload(mesh);
            std::vector<fpgray::Hit> hits(rays.size());
            std::printf("%-16s", argv[d]);
            for (size_t k = 0; k < sizeof(batches) / sizeof(batches[0]); ++k) {
                const size_t b = std::min(batches[k], rays.size());
                const size_t n = std::min(rays.size(), std::max<size_t>(2000, 16 * b));
                const auto t0 = std::chrono::steady_clock::now();
                for (size_t at = 0; at < n; at += b)
                    dev.intersect(sc, rays.data() + at, hits.data() + at, std::min(b, n - at));
                const double s =
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
                const double mr = double(n) / s / 1e6;
                if (d == 1)
                    first[k] = mr;
                std::printf("%7.3f [%4.2fx]", mr, mr / first[k]);
                std::fflush(stdout);
            }
            std::printf("\n");
            // one call of one ray, timed alone, over the first 400 rays
            std::vector<double> us;
            for (size_t i = 0; i < std::min<size_t>(400, rays.size()); ++i) {
                const auto t0 = std::chrono::steady_clock::now();
                dev.intersect(sc, &rays[i], &hits[i], 1);
                us.push_back(
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() *
                    1e6);
            }
            std::sort(us.begin(), us.end());
            std::printf("%-16s one-ray call: best %.1f us, median %.1f us (of %zu)\n", argv[d],
                        us.front(), us[us.size() / 2], us.size());
        }
    }
    return 0;
}
