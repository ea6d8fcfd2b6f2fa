// SPDX-License-Identifier: MIT
// The cycle model's yardstick for its own speed (issue 9): sponza's diffuse
// bounce rays of a 128x128 camera, traced once by the functional traversal
// into the operation traces the model replays. Shared by
// fpgray-timing-bench (make bench) and fpgray-timing-ab (one build against
// another, tests/bench/timing-ab.sh).
#pragma once

#include <time.h>

#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "card_image.hpp"
#include "fpgray/fpgray.hpp"
#include "kdintersect.h"
#include "rays.hpp"
#include "scenes.hpp"
#include "timing_model.h"

namespace fpgbench {

inline double cpu_seconds()
{
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

inline std::string load_average()
{
    std::ifstream f("/proc/loadavg");
    std::string a, b, c;
    f >> a >> b >> c;
    return a + " " + b + " " + c;
}

// The traces own their op arrays; rays point into them.
class SponzaBounceTraces {
public:
    SponzaBounceTraces()
    {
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

        std::vector<fpg_kd_trace> primary_traces;
        std::vector<fpgtest::RefHit> hits;
        const auto primary = fpgtest::camera_rays(fpgtest::scene_camera(name, mesh), 128, 128);
        trace(r, sc, primary, primary_traces, &hits);
        for (auto &x : primary_traces)
            fpg_kd_trace_free(&x);
        const auto bounce = fpgtest::bounce_rays(mesh, primary, hits, 1);
        trace(r, sc, bounce, traces_, nullptr);
        rays_.resize(traces_.size());
        for (size_t i = 0; i < traces_.size(); ++i) {
            rays_[i] = {traces_[i].ops, uint32_t(traces_[i].n), 0, sc.node_base, sc.prim_base,
                        sc.primidx_base};
            ops_ += traces_[i].n;
        }
    }
    ~SponzaBounceTraces()
    {
        for (auto &x : traces_)
            fpg_kd_trace_free(&x);
    }
    SponzaBounceTraces(const SponzaBounceTraces &) = delete;
    SponzaBounceTraces &operator=(const SponzaBounceTraces &) = delete;

    const std::vector<fpg_tm_ray> &rays() const { return rays_; }
    double ops_per_ray() const { return double(ops_) / double(rays_.size()); }

private:
    static void trace(const fpg_ram &r, const fpg_scene &sc, const std::vector<fpgtest::TestRay> &rays,
                      std::vector<fpg_kd_trace> &tr, std::vector<fpgtest::RefHit> *hits)
    {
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
    }

    std::vector<fpg_kd_trace> traces_;
    std::vector<fpg_tm_ray> rays_;
    size_t ops_ = 0;
};

}  // namespace fpgbench
