// SPDX-License-Identifier: MIT
// pbrt-v3's own triangle cases (src/tests/shapes.cpp), restated: the
// "bad case" that must miss, and watertightness of a closed mesh.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "brute_force.hpp"
#include "card_rig.hpp"
#include "geometry.h"
#include "median_tree.hpp"
#include "rng.hpp"

using namespace fpgtest;

namespace {

TEST(Triangle, PbrtBadCaseMisses)
{
    const float p0[3] = {-1113.45459f, -79.049614f, -56.2431908f};
    const float p1[3] = {-1113.45459f, -87.0922699f, -56.2431908f};
    const float p2[3] = {-1113.45459f, -79.2090149f, -56.2431908f};
    fpg_ray ray = {{-1081.47925f, 99.9999542f, 87.7701111f},
                   {-32.1072998f, -183.355865f, -144.607635f},
                   0.9999f};
    fpg_tri_hit hit;
    EXPECT_EQ(fpg_triangle_intersect(p0, p1, p2, &ray, &hit), 0);

    // and through kdintersect
    fpgray::Mesh m;
    m.positions = {p0[0], p0[1], p0[2], p1[0], p1[1], p1[2], p2[0], p2[1], p2[2]};
    m.indices = {0, 1, 2};
    CardRig rig;
    rig.load_image(build_median_image(m));
    inIntersectRay r{};
    r.rayid = 1;
    r.ox = ray.o[0], r.oy = ray.o[1], r.oz = ray.o[2];
    r.dx = ray.d[0], r.dy = ray.d[1], r.dz = ray.d[2];
    r.rtmax = ray.tmax;
    auto out = rig.kdint({r});
    EXPECT_EQ(out[0].intersected, 0u);
}

TEST(Triangle, AgreesWithDoublePrecisionOracle)
{
    Rng rng(7);
    int hits = 0;
    for (int i = 0; i < 20000; ++i) {
        float p[3][3];
        for (auto &v : p)
            for (float &c : v)
                c = rng.uniform() * 2 - 1;
        fpg_ray ray;
        TestRay tr;
        // half the rays aim at a point near the triangle
        const float a = rng.uniform(), b = rng.uniform() * (1 - a);
        for (int k = 0; k < 3; ++k) {
            ray.o[k] = tr.o[k] = rng.uniform() * 4 - 2;
            const float target = p[0][k] + a * (p[1][k] - p[0][k]) + b * (p[2][k] - p[0][k]);
            ray.d[k] = tr.d[k] = (i % 2) ? target - tr.o[k] : rng.uniform() * 2 - 1;
        }
        ray.tmax = tr.tmax = std::numeric_limits<float>::infinity();
        fpg_tri_hit hit;
        double t, u, v;
        bool ref = ray_triangle(tr, p[0], p[1], p[2], &t, &u, &v);
        bool got = fpg_triangle_intersect(p[0], p[1], p[2], &ray, &hit);
        double edge = std::min({u, v, 1 - u - v});
        // cosine between the ray and the triangle's normal: near grazing
        // incidence t is ill-conditioned in any precision
        double e1[3], e2[3], n[3], dl = 0, nl = 0, dn = 0;
        for (int k = 0; k < 3; ++k) {
            e1[k] = double(p[1][k]) - p[0][k];
            e2[k] = double(p[2][k]) - p[0][k];
        }
        n[0] = e1[1] * e2[2] - e1[2] * e2[1];
        n[1] = e1[2] * e2[0] - e1[0] * e2[2];
        n[2] = e1[0] * e2[1] - e1[1] * e2[0];
        for (int k = 0; k < 3; ++k) {
            dl += double(tr.d[k]) * tr.d[k];
            nl += n[k] * n[k];
            dn += n[k] * tr.d[k];
        }
        const double cosine = std::fabs(dn) / std::sqrt(dl * nl);
        if (std::fabs(edge) < 1e-5 || (ref && t < 1e-5) || cosine < 0.2)
            continue;  // too close to call
        ASSERT_EQ(got, ref) << i;
        if (got) {
            ++hits;
            EXPECT_NEAR(hit.t, t, 1e-5 * t);
            EXPECT_NEAR(hit.b1, u, 1e-5);
            EXPECT_NEAR(hit.b2, v, 1e-5);
            EXPECT_NEAR(hit.b0 + hit.b1 + hit.b2, 1.0, 1e-5);
        }
    }
    EXPECT_GT(hits, 1000);
}

// A closed sphere of radius 1 from a jittered 16x16 grid, as pbrt's test.
fpgray::Mesh jittered_sphere(Rng &rng)
{
    const int nt = 16, np = 16;
    fpgray::Mesh m;
    auto add = [&](double th, double ph) {
        m.positions.push_back(float(std::sin(th) * std::cos(ph)));
        m.positions.push_back(float(std::sin(th) * std::sin(ph)));
        m.positions.push_back(float(std::cos(th)));
    };
    add(0, 0);  // north pole: vertex 0
    for (int t = 1; t < nt; ++t)
        for (int p = 0; p < np; ++p) {
            const double jt = (rng.uniform() - 0.5) * 0.5, jp = (rng.uniform() - 0.5) * 0.5;
            add(M_PI * (t + jt) / nt, 2 * M_PI * (p + jp) / np);
        }
    add(M_PI, 0);  // south pole
    const uint32_t south = uint32_t(m.vertex_count() - 1);
    auto ring = [&](int t, int p) { return uint32_t(1 + (t - 1) * np + ((p + np) % np)); };
    for (int p = 0; p < np; ++p)
        m.indices.insert(m.indices.end(), {0u, ring(1, p), ring(1, p + 1)});
    for (int t = 1; t + 1 < nt; ++t)
        for (int p = 0; p < np; ++p) {
            m.indices.insert(m.indices.end(), {ring(t, p), ring(t + 1, p), ring(t + 1, p + 1)});
            m.indices.insert(m.indices.end(), {ring(t, p), ring(t + 1, p + 1), ring(t, p + 1)});
        }
    for (int p = 0; p < np; ++p)
        m.indices.insert(m.indices.end(), {ring(nt - 1, p), south, ring(nt - 1, p + 1)});
    return m;
}

TEST(Triangle, WatertightFromInsideAClosedMesh)
{
    Rng rng(12111);
    fpgray::Mesh m = jittered_sphere(rng);
    CardRig rig;
    rig.load_image(build_median_image(m, 2, 12));
    const int n = 100000;
    std::vector<inIntersectRay> rays(n);
    for (int i = 0; i < n; ++i) {
        Rng r(uint64_t(i) + 1);
        float o[3];
        do {  // uniformly inside the ball of radius 0.5
            for (float &c : o)
                c = r.uniform() - 0.5f;
        } while (o[0] * o[0] + o[1] * o[1] + o[2] * o[2] > 0.25f);
        float d[3];
        if (i % 2) {  // aimed exactly at a mesh vertex
            size_t v = r.below(uint32_t(m.vertex_count()));
            for (int k = 0; k < 3; ++k)
                d[k] = m.positions[3 * v + size_t(k)] - o[k];
        } else {
            do {
                for (float &c : d)
                    c = 2 * r.uniform() - 1;
            } while (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < 1e-4f);
        }
        rays[size_t(i)] = {uint32_t(i), o[0], o[1], o[2], d[0], d[1], d[2], {INFINITY}};
    }
    auto out = rig.kdint(rays);
    int missed = 0;
    for (int i = 0; i < n; ++i)
        missed += out[size_t(i)].intersected != 1;
    EXPECT_EQ(missed, 0) << "rays escaped a closed mesh";
    EXPECT_EQ(rig.reg(FPG_REG_ERROR), 0u);
}

}  // namespace

namespace {

// pbrt's conservative bound delta_t rejects a hit closer than the error of
// t: this long sliver from shared/scenes/sponza, hit 0.0174 from the origin
// with delta_t = 0.0216, is a miss for pbrt (and the card), although an
// exact intersector hits it.
TEST(Triangle, DeltaTGuardRejectsHitsWithinTheErrorBound)
{
    const float p0[3] = {0.00724000018f, 5.78981209f, 2.48848796f};
    const float p1[3] = {10.8942404f, 5.78981209f, 2.48848796f};
    const float p2[3] = {10.8997898f, 5.75831223f, 2.49403691f};
    fpg_ray ray = {{10.8930893f, 5.77627707f, 2.47953367f},
                   {-0.717467785f, -0.150925562f, 0.680045187f},
                   INFINITY};
    fpg_tri_hit hit;
    EXPECT_EQ(fpg_triangle_intersect(p0, p1, p2, &ray, &hit), 0);
    TestRay tr{{ray.o[0], ray.o[1], ray.o[2]}, {ray.d[0], ray.d[1], ray.d[2]}, ray.tmax};
    double t, u, v;
    EXPECT_TRUE(ray_triangle(tr, p0, p1, p2, &t, &u, &v));
    EXPECT_NEAR(t, 0.01735, 1e-4);
    // moved back along the ray, the same triangle is hit
    for (int k = 0; k < 3; ++k)
        ray.o[k] -= ray.d[k];
    EXPECT_EQ(fpg_triangle_intersect(p0, p1, p2, &ray, &hit), 1);
    EXPECT_NEAR(hit.t, 1.01735, 1e-4);
}

}  // namespace
