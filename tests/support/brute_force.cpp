// SPDX-License-Identifier: MIT
#include "brute_force.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

namespace fpgtest {

bool ray_triangle(const TestRay &ray, const float *p0, const float *p1, const float *p2,
                  double *t, double *u, double *v)
{
    const double e1[3] = {double(p1[0]) - p0[0], double(p1[1]) - p0[1], double(p1[2]) - p0[2]};
    const double e2[3] = {double(p2[0]) - p0[0], double(p2[1]) - p0[1], double(p2[2]) - p0[2]};
    const double d[3] = {ray.d[0], ray.d[1], ray.d[2]};
    const double pv[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2],
                          d[0] * e2[1] - d[1] * e2[0]};
    const double det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
    if (det == 0 || !std::isfinite(det)) {
        *u = *v = -1;
        return false;
    }
    const double inv = 1.0 / det;
    const double s[3] = {double(ray.o[0]) - p0[0], double(ray.o[1]) - p0[1],
                         double(ray.o[2]) - p0[2]};
    *u = (s[0] * pv[0] + s[1] * pv[1] + s[2] * pv[2]) * inv;
    const double q[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2],
                         s[0] * e1[1] - s[1] * e1[0]};
    *v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) * inv;
    *t = (e2[0] * q[0] + e2[1] * q[1] + e2[2] * q[2]) * inv;
    return *u >= 0 && *v >= 0 && *u + *v <= 1 && *t > 0 && *t <= double(ray.tmax);
}

template <typename Fn>
static void parallel(size_t n, unsigned threads, Fn fn)
{
    if (threads == 0)
        threads = std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::thread> pool;
    for (unsigned w = 0; w < threads; ++w)
        pool.emplace_back([=] {
            for (size_t i = w; i < n; i += threads)
                fn(i);
        });
    for (auto &th : pool)
        th.join();
}

std::vector<RefHit> brute_force_nearest(const fpgray::Mesh &mesh, const std::vector<TestRay> &rays,
                                        unsigned threads)
{
    std::vector<RefHit> out(rays.size());
    parallel(rays.size(), threads, [&](size_t i) {
        RefHit best;
        TestRay r = rays[i];
        for (size_t p = 0; p < mesh.triangle_count(); ++p) {
            double t, u, v;
            if (ray_triangle(r, mesh.vertex(p, 0), mesh.vertex(p, 1), mesh.vertex(p, 2), &t, &u,
                             &v) &&
                (!best.hit || t < best.t)) {
                best.hit = true;
                best.t = t;
                best.prim = uint32_t(p);
                best.u = u;
                best.v = v;
            }
        }
        out[i] = best;
    });
    return out;
}

std::vector<bool> brute_force_any(const fpgray::Mesh &mesh, const std::vector<TestRay> &rays,
                                  unsigned threads)
{
    std::vector<char> out(rays.size(), 0);
    parallel(rays.size(), threads, [&](size_t i) {
        for (size_t p = 0; p < mesh.triangle_count(); ++p) {
            double t, u, v;
            if (ray_triangle(rays[i], mesh.vertex(p, 0), mesh.vertex(p, 1), mesh.vertex(p, 2), &t,
                             &u, &v)) {
                out[i] = 1;
                return;
            }
        }
    });
    return std::vector<bool>(out.begin(), out.end());
}

}  // namespace fpgtest
