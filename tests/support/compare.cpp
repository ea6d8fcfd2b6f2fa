// SPDX-License-Identifier: MIT
#include "compare.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fpgtest {

static double margin(double u, double v) { return std::min({u, v, 1 - u - v}); }

// Oracle's barycentric margin of triangle p for this ray (negative: outside).
static double margin_of(const fpgray::Mesh &mesh, const TestRay &ray, uint32_t p)
{
    if (p >= mesh.triangle_count())
        return -1e30;
    double t, u, v;
    ray_triangle(ray, mesh.vertex(p, 0), mesh.vertex(p, 1), mesh.vertex(p, 2), &t, &u, &v);
    return margin(u, v);
}

// pbrt-v3's conservative bound delta_t below which Triangle::Intersect
// rejects a hit (a guard against self-intersection), evaluated here in
// double from its published formula. A hit nearer than this is a miss for
// pbrt and for the card: not a disagreement.
static double pbrt_delta_t(const TestRay &ray, const float *p0, const float *p1, const float *p2)
{
    const double eps = std::ldexp(1.0, -24);
    auto gamma = [&](int n) { return n * eps / (1 - n * eps); };
    double d[3] = {ray.d[0], ray.d[1], ray.d[2]};
    int kz = std::fabs(d[0]) > std::fabs(d[1]) ? (std::fabs(d[0]) > std::fabs(d[2]) ? 0 : 2)
                                               : (std::fabs(d[1]) > std::fabs(d[2]) ? 1 : 2);
    int kx = (kz + 1) % 3, ky = (kx + 1) % 3;
    const float *p[3] = {p0, p1, p2};
    double x[3], y[3], z[3];
    for (int i = 0; i < 3; ++i) {
        double a[3] = {double(p[i][0]) - ray.o[0], double(p[i][1]) - ray.o[1],
                       double(p[i][2]) - ray.o[2]};
        x[i] = a[kx] - d[kx] / d[kz] * a[kz];
        y[i] = a[ky] - d[ky] / d[kz] * a[kz];
        z[i] = a[kz] / d[kz];
    }
    double e0 = x[1] * y[2] - y[1] * x[2], e1 = x[2] * y[0] - y[2] * x[0],
           e2 = x[0] * y[1] - y[0] * x[1];
    double det = e0 + e1 + e2;
    if (det == 0)
        return 0;
    double mz = std::max({std::fabs(z[0]), std::fabs(z[1]), std::fabs(z[2])});
    double mx = std::max({std::fabs(x[0]), std::fabs(x[1]), std::fabs(x[2])});
    double my = std::max({std::fabs(y[0]), std::fabs(y[1]), std::fabs(y[2])});
    double dz = gamma(3) * mz, dx = gamma(5) * (mx + mz), dy = gamma(5) * (my + mz);
    double de = 2 * (gamma(2) * mx * my + dy * mx + dx * my);
    double me = std::max({std::fabs(e0), std::fabs(e1), std::fabs(e2)});
    return 3 * (gamma(3) * me * mz + de * mz + dz * me) / std::fabs(det);
}

// The model missed triangle `prim` that the reference hits at t: is t
// inside pbrt's rejection bound (with 5% slack for float evaluation)?
bool within_pbrt_guard(const fpgray::Mesh &mesh, const TestRay &ray, uint32_t prim, double t)
{
    return t <= 1.05 * pbrt_delta_t(ray, mesh.vertex(prim, 0), mesh.vertex(prim, 1),
                                    mesh.vertex(prim, 2));
}

bool CompareStats::ok(const Tolerance &tol) const
{
    return failures == 0 && double(ties + grazes + guarded) <= tol.max_ambiguous * double(rays);
}

std::string CompareStats::summary() const
{
    std::ostringstream s;
    s << rays << " rays, " << hits << " hits, " << ties << " ties, " << grazes << " grazes, "
      << guarded << " within pbrt's t guard, " << near_origin << " near-origin t, " << failures << " failed, max |dt|/t " << max_rel_dt;
    for (const auto &f : failed)
        s << "\n  " << f;
    return s.str();
}

void compare_one(const fpgray::Mesh &mesh, const TestRay &ray, const Observed &got,
                 const RefHit &ref, CompareStats &st, size_t index, const Tolerance &tol)
{
    st.rays++;
    auto fail = [&](const char *why) {
        st.failures++;
        if (st.failed.size() < 10) {
            std::ostringstream s;
            s << "ray " << index << ": " << why << " (got " << (got.hit ? "hit" : "miss") << " t "
              << got.t << " prim " << got.prim << "; ref " << (ref.hit ? "hit" : "miss") << " t "
              << ref.t << " prim " << ref.prim << ")";
            st.failed.push_back(s.str());
        }
    };
    if (!got.hit && !ref.hit)
        return;
    if (got.hit && ref.hit) {
        st.hits++;
        const double rel = std::fabs(double(got.t) - ref.t) / ref.t;
        if (got.prim == ref.prim) {
            st.max_rel_dt = std::max(st.max_rel_dt, rel);
            // |dt|/t <= 1e-5; a hit much nearer than the origin's magnitude
            // cannot be that exact in float (the origin itself is only
            // known to an ulp): there |dt| may be 8 ulps of the origin
            const double o = std::max({std::fabs(ray.o[0]), std::fabs(ray.o[1]),
                                       std::fabs(ray.o[2])});
            const double slack = std::ldexp(o, -20);
            if (!(std::fabs(double(got.t) - ref.t) <= tol.rel_t * ref.t + slack))
                fail("same triangle, t differs");
            else if (rel > tol.rel_t)
                st.near_origin++;
            return;
        }
        if (rel <= tol.rel_t) {
            st.ties++;
            return;
        }
        // different triangles at different distances: one side grazed
        // farther than the reference: the nearer triangle was grazed;
        // nearer: the triangle hit was grazed (the reference missed it)
        const bool grazed = double(got.t) > ref.t
                                ? margin(ref.u, ref.v) < tol.graze
                                : margin_of(mesh, ray, got.prim) > -tol.graze;
        if (grazed) {
            st.grazes++;
            return;
        }
        if (double(got.t) > ref.t && within_pbrt_guard(mesh, ray, ref.prim, ref.t)) {
            st.guarded++;
            return;
        }
        fail("different triangle");
        return;
    }
    if (got.hit) {
        if (margin_of(mesh, ray, got.prim) > -tol.graze)
            st.grazes++;
        else
            fail("hit where the reference misses");
        return;
    }
    if (margin(ref.u, ref.v) < tol.graze)
        st.grazes++;
    else if (within_pbrt_guard(mesh, ray, ref.prim, ref.t))
        st.guarded++;
    else
        fail("miss where the reference hits");
}

}  // namespace fpgtest
