// SPDX-License-Identifier: MIT
#include "verify.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fpgex {
namespace {

// Distance of the ray's crossing with triangle p to the triangle's edges,
// in barycentric units (negative: outside), in double.
double edge_margin(const fpgray::Mesh &m, uint32_t p, const DumpRecord &r)
{
    if (p >= m.triangle_count())
        return -1e30;
    const float *a = m.vertex(p, 0), *b = m.vertex(p, 1), *c = m.vertex(p, 2);
    double e1[3], e2[3], s[3], d[3] = {r.dir[0], r.dir[1], r.dir[2]};
    for (int k = 0; k < 3; ++k) {
        e1[k] = double(b[k]) - a[k];
        e2[k] = double(c[k]) - a[k];
        s[k] = double(r.org[k]) - a[k];
    }
    const double pv[3] = {d[1] * e2[2] - d[2] * e2[1], d[2] * e2[0] - d[0] * e2[2],
                          d[0] * e2[1] - d[1] * e2[0]};
    const double det = e1[0] * pv[0] + e1[1] * pv[1] + e1[2] * pv[2];
    if (det == 0)
        return -1e30;
    const double q[3] = {s[1] * e1[2] - s[2] * e1[1], s[2] * e1[0] - s[0] * e1[2],
                         s[0] * e1[1] - s[1] * e1[0]};
    const double u = (s[0] * pv[0] + s[1] * pv[1] + s[2] * pv[2]) / det;
    const double v = (d[0] * q[0] + d[1] * q[1] + d[2] * q[2]) / det;
    return std::min({u, v, 1 - u - v});
}

// pbrt's conservative bound delta_t (Triangle::Intersect): a hit nearer
// than it is a miss for pbrt and the card, though not for Embree.
double delta_t(const fpgray::Mesh &m, uint32_t p, const DumpRecord &r)
{
    const double eps = std::ldexp(1.0, -24);
    auto gamma = [&](int n) { return n * eps / (1 - n * eps); };
    const double d[3] = {r.dir[0], r.dir[1], r.dir[2]};
    const int kz = std::fabs(d[0]) > std::fabs(d[1]) ? (std::fabs(d[0]) > std::fabs(d[2]) ? 0 : 2)
                                                     : (std::fabs(d[1]) > std::fabs(d[2]) ? 1 : 2);
    const int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
    double x[3], y[3], z[3];
    for (int i = 0; i < 3; ++i) {
        const float *v = m.vertex(p, i);
        const double a[3] = {double(v[0]) - r.org[0], double(v[1]) - r.org[1], double(v[2]) - r.org[2]};
        x[i] = a[kx] - d[kx] / d[kz] * a[kz];
        y[i] = a[ky] - d[ky] / d[kz] * a[kz];
        z[i] = a[kz] / d[kz];
    }
    const double e[3] = {x[1] * y[2] - y[1] * x[2], x[2] * y[0] - y[2] * x[0], x[0] * y[1] - y[0] * x[1]};
    const double det = e[0] + e[1] + e[2];
    if (det == 0)
        return 0;
    const double mz = std::max({std::fabs(z[0]), std::fabs(z[1]), std::fabs(z[2])});
    const double mx = std::max({std::fabs(x[0]), std::fabs(x[1]), std::fabs(x[2])});
    const double my = std::max({std::fabs(y[0]), std::fabs(y[1]), std::fabs(y[2])});
    const double dz = gamma(3) * mz, dx = gamma(5) * (mx + mz), dy = gamma(5) * (my + mz);
    const double de = 2 * (gamma(2) * mx * my + dy * mx + dx * my);
    const double me = std::max({std::fabs(e[0]), std::fabs(e[1]), std::fabs(e[2])});
    return 3 * (gamma(3) * me * mz + de * mz + dz * me) / std::fabs(det);
}

}  // namespace

void Verdict::merge(const Verdict &o)
{
    checked += o.checked;
    ties += o.ties;
    failed += o.failed;
    for (const auto &f : o.failures)
        if (failures.size() < 10)
            failures.push_back(f);
}

void verify(const fpgray::Mesh &mesh, const DumpRecord &ref, const fpgray::Hit &hit, size_t index,
            Verdict &v)
{
    const double graze = 1e-4;
    v.checked++;
    const bool ref_hit = ref.prim != 0xffffffffu;
    auto fail = [&](const char *why) {
        v.failed++;
        if (v.failures.size() < 10) {
            std::ostringstream s;
            s << "ray " << index << ": " << why << " (got "
              << (hit.hit() ? "prim " + std::to_string(hit.prim_id) : std::string("miss")) << " t "
              << hit.t << ", reference "
              << (ref_hit ? "prim " + std::to_string(ref.prim) : std::string("miss")) << " t "
              << ref.t << ")";
            v.failures.push_back(s.str());
        }
    };
    if (!hit.hit() && !ref_hit)
        return;
    if (hit.hit() && ref_hit) {
        const double dt = std::fabs(double(hit.t) - ref.t);
        // float positions limit t to a few ulps of the origin's magnitude
        const double o = std::max({std::fabs(ref.org[0]), std::fabs(ref.org[1]), std::fabs(ref.org[2])});
        const bool close = dt <= 1e-5 * ref.t + std::ldexp(o, -20);
        if (hit.prim_id == ref.prim) {
            if (!close)
                fail("distance differs");
        } else if (close || edge_margin(mesh, ref.prim, ref) < graze ||
                   edge_margin(mesh, hit.prim_id, ref) > -graze ||
                   ref.t <= 1.05 * delta_t(mesh, ref.prim, ref)) {
            v.ties++;
        } else {
            fail("different triangle");
        }
        return;
    }
    const uint32_t p = hit.hit() ? hit.prim_id : ref.prim;
    if (std::fabs(edge_margin(mesh, p, ref)) < graze ||
        (ref_hit && ref.t <= 1.05 * delta_t(mesh, ref.prim, ref)))
        v.ties++;  // grazing, or inside pbrt's t bound: right within float error
    else
        fail(hit.hit() ? "hit where the reference misses" : "miss where the reference hits");
}

}  // namespace fpgex
