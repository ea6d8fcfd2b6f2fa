// SPDX-License-Identifier: MIT
#include "path_tracer.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>

namespace fpgex {
namespace {

using V3 = std::array<double, 3>;

V3 sub(const float *a, const float *b) { return {double(a[0]) - b[0], double(a[1]) - b[1], double(a[2]) - b[2]}; }
double dot(const V3 &a, const V3 &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
V3 cross(const V3 &a, const V3 &b)
{
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
V3 normalize(V3 v)
{
    const double l = std::sqrt(dot(v, v));
    return l > 0 ? V3{v[0] / l, v[1] / l, v[2] / l} : v;
}

// splitmix64 over the path's coordinates: a counter-based random stream
double rnd(uint64_t seed, uint64_t pixel, uint64_t sample, uint64_t depth, uint64_t dim)
{
    uint64_t z = seed * 0x9e3779b97f4a7c15ull ^ (pixel << 20) ^ (sample << 8) ^ (depth << 4) ^ dim;
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    z ^= z >> 31;
    return double(z >> 11) * (1.0 / 9007199254740992.0);
}

struct Path {
    uint32_t pixel;
    double weight[3];
};

struct Pending {  // a light sample waiting for its shadow ray
    uint32_t pixel;
    double value[3];
};

}  // namespace

std::vector<float> render(Tracer &tracer, const SceneDesc &sc, const RenderSettings &s,
                          RenderStats &st, const std::function<void(double, double)> &progress)
{
    const auto t0 = std::chrono::steady_clock::now();
    const size_t npix = size_t(s.width) * size_t(s.height);
    std::vector<double> acc(npix * 3, 0.0);

    // camera basis
    V3 fwd = normalize(sub(sc.camera.look, sc.camera.eye));
    V3 up0 = {sc.camera.up[0], sc.camera.up[1], sc.camera.up[2]};
    V3 right = normalize(cross(fwd, up0));
    V3 up = cross(right, fwd);
    const double th = std::tan(sc.camera.fov_deg * M_PI / 360.0), aspect = double(s.width) / s.height;

    float lo[3], hi[3];
    for (int k = 0; k < 3; ++k) {
        lo[k] = 1e30f;
        hi[k] = -1e30f;
    }
    for (size_t i = 0; i < sc.mesh.vertex_count(); ++i)
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], sc.mesh.positions[3 * i + size_t(k)]);
            hi[k] = std::max(hi[k], sc.mesh.positions[3 * i + size_t(k)]);
        }
    const double eps = 1e-4 * std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});

    std::vector<fpgray::Ray> rays, shadow;
    std::vector<fpgray::Hit> hits;
    std::vector<uint8_t> blocked;
    std::vector<Path> paths, next_paths;
    std::vector<Pending> pending;
    std::vector<fpgray::Ray> next_rays;
    const double total_batches = double(s.spp) * (s.max_depth + 1);
    double batches = 0, trace = 0;
    auto timed = [&](auto fn) {
        const auto a = std::chrono::steady_clock::now();
        fn();
        trace += std::chrono::duration<double>(std::chrono::steady_clock::now() - a).count();
    };

    for (int sample = 0; sample < s.spp; ++sample) {
        rays.resize(npix);
        paths.resize(npix);
        for (uint32_t p = 0; p < npix; ++p) {
            const int x = int(p % uint32_t(s.width)), y = int(p / uint32_t(s.width));
            const double jx = rnd(s.seed, p, uint64_t(sample), 0, 0);
            const double jy = rnd(s.seed, p, uint64_t(sample), 0, 1);
            const double sx = (2 * (x + jx) / s.width - 1) * th * aspect;
            const double sy = (1 - 2 * (y + jy) / s.height) * th;
            V3 d = normalize({fwd[0] + sx * right[0] + sy * up[0], fwd[1] + sx * right[1] + sy * up[1],
                              fwd[2] + sx * right[2] + sy * up[2]});
            fpgray::Ray &r = rays[p];
            for (int k = 0; k < 3; ++k) {
                r.org[k] = sc.camera.eye[k];
                r.dir[k] = float(d[size_t(k)]);
            }
            r.tmax = INFINITY;
            paths[p] = Path{p, {1, 1, 1}};
        }
        st.camera_rays += rays.size();

        for (int depth = 0; depth <= s.max_depth && !rays.empty(); ++depth) {
            timed([&] { tracer.intersect(rays, hits); });
            shadow.clear();
            pending.clear();
            next_rays.clear();
            next_paths.clear();
            for (size_t i = 0; i < rays.size(); ++i) {
                const Path &path = paths[i];
                const fpgray::Ray &r = rays[i];
                if (!hits[i].hit()) {
                    for (int k = 0; k < 3; ++k)
                        acc[3 * path.pixel + size_t(k)] += path.weight[k] * sc.sky[k];
                    continue;
                }
                const uint32_t prim = hits[i].prim_id;
                const float *p0 = sc.mesh.vertex(prim, 0), *p1 = sc.mesh.vertex(prim, 1),
                            *p2 = sc.mesh.vertex(prim, 2);
                V3 n = normalize(cross(sub(p1, p0), sub(p2, p0)));
                const V3 dir = {r.dir[0], r.dir[1], r.dir[2]};
                if (dot(n, dir) > 0)
                    n = {-n[0], -n[1], -n[2]};
                const double t = hits[i].t;
                const V3 pos = {r.org[0] + t * dir[0], r.org[1] + t * dir[1], r.org[2] + t * dir[2]};
                const V3 org = {pos[0] + eps * n[0], pos[1] + eps * n[1], pos[2] + eps * n[2]};
                const auto &alb = sc.albedo[sc.material.empty() ? 0 : sc.material[prim]];
                const uint64_t px = path.pixel, smp = uint64_t(sample), dp = uint64_t(depth) + 1;

                // next-event estimation: one light sample, one shadow ray
                auto add_light = [&](const V3 &wi, double dist, const double value[3]) {
                    fpgray::Ray sr;
                    for (int k = 0; k < 3; ++k) {
                        sr.org[k] = float(org[size_t(k)]);
                        sr.dir[k] = float(wi[size_t(k)]);
                    }
                    sr.tmax = std::isinf(dist) ? INFINITY : float(dist * (1 - 1e-4));
                    shadow.push_back(sr);
                    Pending pd{path.pixel, {}};
                    for (int k = 0; k < 3; ++k)
                        pd.value[k] = value[k];
                    pending.push_back(pd);
                };
                if (sc.has_rect_light) {
                    const double u = rnd(s.seed, px, smp, dp, 2), v = rnd(s.seed, px, smp, dp, 3);
                    V3 q, eu = {sc.rect.edge_u[0], sc.rect.edge_u[1], sc.rect.edge_u[2]},
                          ev = {sc.rect.edge_v[0], sc.rect.edge_v[1], sc.rect.edge_v[2]};
                    for (int k = 0; k < 3; ++k)
                        q[size_t(k)] = sc.rect.corner[k] + u * eu[size_t(k)] + v * ev[size_t(k)];
                    V3 w = {q[0] - org[0], q[1] - org[1], q[2] - org[2]};
                    const double d2 = dot(w, w), dist = std::sqrt(d2);
                    w = {w[0] / dist, w[1] / dist, w[2] / dist};
                    const V3 ln = normalize(cross(eu, ev));
                    const double area = std::sqrt(dot(cross(eu, ev), cross(eu, ev)));
                    const double cs = dot(n, w), cl = std::fabs(dot(ln, w));
                    if (cs > 0 && cl > 0) {
                        double val[3];
                        for (int k = 0; k < 3; ++k)
                            val[k] = path.weight[k] * alb[size_t(k)] / M_PI * sc.rect.emission[k] *
                                     cs * cl / d2 * area;
                        add_light(w, dist, val);
                    }
                }
                if (sc.has_sun) {
                    const V3 w = {sc.sun_dir[0], sc.sun_dir[1], sc.sun_dir[2]};
                    const double cs = dot(n, w);
                    if (cs > 0) {
                        double val[3];
                        for (int k = 0; k < 3; ++k)
                            val[k] = path.weight[k] * alb[size_t(k)] / M_PI * sc.sun_irradiance[k] * cs;
                        add_light(w, INFINITY, val);
                    }
                }

                // continue the path: cosine-weighted bounce, Russian roulette
                if (depth == s.max_depth)
                    continue;
                Path np = path;
                for (int k = 0; k < 3; ++k)
                    np.weight[k] *= alb[size_t(k)];
                if (depth >= 2) {
                    const double q = std::min(0.95, std::max({np.weight[0], np.weight[1], np.weight[2]}));
                    if (rnd(s.seed, px, smp, dp, 4) >= q)
                        continue;
                    for (double &w : np.weight)
                        w /= q;
                }
                const double u1 = rnd(s.seed, px, smp, dp, 5), u2 = rnd(s.seed, px, smp, dp, 6);
                const double rr = std::sqrt(u1), phi = 2 * M_PI * u2;
                V3 a = std::fabs(n[0]) > 0.9 ? V3{0, 1, 0} : V3{1, 0, 0};
                V3 t1 = normalize(cross(n, a)), t2 = cross(n, t1);
                const double lx = rr * std::cos(phi), ly = rr * std::sin(phi),
                             lz = std::sqrt(std::max(0.0, 1 - u1));
                fpgray::Ray nr;
                for (int k = 0; k < 3; ++k) {
                    nr.org[k] = float(org[size_t(k)]);
                    nr.dir[k] = float(lx * t1[size_t(k)] + ly * t2[size_t(k)] + lz * n[size_t(k)]);
                }
                nr.tmax = INFINITY;
                next_rays.push_back(nr);
                next_paths.push_back(np);
            }
            if (!shadow.empty()) {
                timed([&] { tracer.occluded(shadow, blocked); });
                st.shadow_rays += shadow.size();
                for (size_t i = 0; i < shadow.size(); ++i)
                    if (!blocked[i])
                        for (int k = 0; k < 3; ++k)
                            acc[3 * pending[i].pixel + size_t(k)] += pending[i].value[k];
            }
            rays.swap(next_rays);
            paths.swap(next_paths);
            st.bounce_rays += rays.size();
            batches += 1;
            if (progress)
                progress(batches / total_batches, double(st.total()));
        }
        batches = double(sample + 1) * (s.max_depth + 1);
        if (progress)
            progress(batches / total_batches, double(st.total()));
    }
    std::vector<float> img(npix * 3);
    for (size_t i = 0; i < img.size(); ++i)
        img[i] = float(acc[i] / s.spp);
    st.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    st.trace_seconds = trace;
    return img;
}

std::vector<uint8_t> to_rgb8(const std::vector<float> &img)
{
    std::vector<uint8_t> out(img.size());
    for (size_t i = 0; i < img.size(); ++i) {
        const float c = std::min(1.0f, std::max(0.0f, img[i]));
        out[i] = uint8_t(std::lround(255.0 * std::pow(double(c), 1 / 2.2)));
    }
    return out;
}

}  // namespace fpgex
