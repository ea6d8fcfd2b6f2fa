// SPDX-License-Identifier: MIT
// The same as hello_thesis with the modern API: a scene, four rays, hits.
#include <cmath>
#include <cstdio>

#include "fpgray/fpgray.hpp"

int main(int argc, char **argv)
{
    try {
        fpgray::Device dev;  // $FPGRAY_DEVICE, /dev/fpgray0, or the in-process card
        fpgray::Scene bunny =
            dev.upload(fpgray::load_mesh(argc > 1 ? argv[1] : FPGRAY_SCENES_DIR "/stanford-bunny.obj"));
        const float o[3] = {-0.02f, 0.10f, 0.4f};
        const float target[4][3] = {{-0.02f, 0.10f, 0.0f}, {-0.06f, 0.16f, 0.0f},
                                    {0.20f, 0.10f, 0.0f}, {-0.02f, 0.10f, 0.5f}};
        std::vector<fpgray::Ray> rays;
        for (const auto &t : target)
            rays.push_back({{o[0], o[1], o[2]}, {t[0] - o[0], t[1] - o[1], t[2] - o[2]}, INFINITY});
        std::vector<fpgray::Hit> hits = dev.intersect(bunny, rays);
        std::vector<uint8_t> shadowed = dev.occluded(bunny, rays);
        std::printf("device %s (%s), scene in slot %u: %zu nodes, depth %d\n",
                    dev.info().name.c_str(), dev.info().backend.c_str(), bunny.slot(),
                    bunny.stats().nodes, bunny.stats().depth);
        for (size_t i = 0; i < hits.size(); ++i) {
            if (hits[i].hit())
                std::printf("ray %zu: hit triangle %u at t=%f (u %.3f, v %.3f), occluded %d\n", i,
                            hits[i].prim_id, hits[i].t, hits[i].u, hits[i].v, shadowed[i]);
            else
                std::printf("ray %zu: miss, occluded %d\n", i, shadowed[i]);
        }
    } catch (const fpgray::Error &e) {
        std::fprintf(stderr, "hello_modern: %s\n", e.what());
        return 1;
    }
    return 0;
}
