// SPDX-License-Identifier: MIT
#include "rays.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rng.hpp"

namespace fpgtest {

namespace {
void normalize(double v[3])
{
    double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int i = 0; i < 3; ++i)
        v[i] /= l;
}
void cross(const double a[3], const double b[3], double c[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}
}  // namespace

void mesh_bounds(const fpgray::Mesh &mesh, float lo[3], float hi[3])
{
    for (int k = 0; k < 3; ++k) {
        lo[k] = std::numeric_limits<float>::infinity();
        hi[k] = -lo[k];
    }
    for (size_t i = 0; i < mesh.vertex_count(); ++i)
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], mesh.positions[3 * i + size_t(k)]);
            hi[k] = std::max(hi[k], mesh.positions[3 * i + size_t(k)]);
        }
}

Camera framing_camera(const fpgray::Mesh &mesh, bool inside)
{
    float lo[3], hi[3];
    mesh_bounds(mesh, lo, hi);
    Camera cam;
    double c[3], r = 0;
    for (int k = 0; k < 3; ++k) {
        c[k] = 0.5 * (double(lo[k]) + hi[k]);
        r += 0.25 * (double(hi[k]) - lo[k]) * (double(hi[k]) - lo[k]);
    }
    r = std::sqrt(r);
    if (inside) {
        for (int k = 0; k < 3; ++k) {
            cam.eye[k] = float(c[k]);
            cam.look[k] = float(c[k]);
        }
        cam.eye[1] = float(lo[1] + 0.3 * (hi[1] - lo[1]));
        cam.look[1] = cam.eye[1];
        cam.look[0] = float(c[0] + r);
        cam.fov_deg = 70;
        return cam;
    }
    double dir[3] = {0.35, 0.45, 1.0};
    normalize(dir);
    for (int k = 0; k < 3; ++k) {
        cam.eye[k] = float(c[k] + 2.2 * r * dir[k]);
        cam.look[k] = float(c[k]);
    }
    return cam;
}

Camera scene_camera(const std::string &file_name, const fpgray::Mesh &mesh)
{
    if (file_name.find("cornell") != std::string::npos) {
        float lo[3], hi[3];
        mesh_bounds(mesh, lo, hi);
        Camera cam;
        const float cx = 0.5f * (lo[0] + hi[0]), cy = 0.5f * (lo[1] + hi[1]);
        cam.eye[0] = cx, cam.eye[1] = cy, cam.eye[2] = lo[2] - 1.45f * (hi[2] - lo[2]);
        cam.look[0] = cx, cam.look[1] = cy, cam.look[2] = lo[2];
        cam.fov_deg = 39;
        return cam;
    }
    return framing_camera(mesh, file_name.find("sponza") != std::string::npos);
}

std::vector<TestRay> camera_rays(const Camera &cam, int width, int height)
{
    double fwd[3], right[3], up[3], upv[3] = {cam.up[0], cam.up[1], cam.up[2]};
    for (int k = 0; k < 3; ++k)
        fwd[k] = double(cam.look[k]) - cam.eye[k];
    normalize(fwd);
    cross(fwd, upv, right);
    normalize(right);
    cross(right, fwd, up);
    const double tan_half = std::tan(cam.fov_deg * M_PI / 360.0);
    const double aspect = double(width) / height;
    std::vector<TestRay> rays;
    rays.reserve(size_t(width) * size_t(height));
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const double sx = (2 * (x + 0.5) / width - 1) * tan_half * aspect;
            const double sy = (1 - 2 * (y + 0.5) / height) * tan_half;
            double d[3];
            for (int k = 0; k < 3; ++k)
                d[k] = fwd[k] + sx * right[k] + sy * up[k];
            normalize(d);
            TestRay r;
            for (int k = 0; k < 3; ++k) {
                r.o[k] = cam.eye[k];
                r.d[k] = float(d[k]);
            }
            r.tmax = std::numeric_limits<float>::infinity();
            rays.push_back(r);
        }
    return rays;
}

std::vector<TestRay> bounce_rays(const fpgray::Mesh &mesh, const std::vector<TestRay> &primary,
                                 const std::vector<RefHit> &hits, uint64_t seed)
{
    float lo[3], hi[3];
    mesh_bounds(mesh, lo, hi);
    double diag = 0;
    for (int k = 0; k < 3; ++k)
        diag = std::max(diag, double(hi[k]) - lo[k]);
    Rng rng(seed);
    std::vector<TestRay> out;
    for (size_t i = 0; i < primary.size(); ++i) {
        if (!hits[i].hit)
            continue;
        const TestRay &r = primary[i];
        const float *p0 = mesh.vertex(hits[i].prim, 0), *p1 = mesh.vertex(hits[i].prim, 1),
                    *p2 = mesh.vertex(hits[i].prim, 2);
        double e1[3], e2[3], n[3], p[3];
        for (int k = 0; k < 3; ++k) {
            e1[k] = double(p1[k]) - p0[k];
            e2[k] = double(p2[k]) - p0[k];
            p[k] = r.o[k] + hits[i].t * r.d[k];
        }
        cross(e1, e2, n);
        normalize(n);
        if (n[0] * r.d[0] + n[1] * r.d[1] + n[2] * r.d[2] > 0)
            for (double &c : n)
                c = -c;
        // cosine-weighted direction around n
        const double u1 = rng.uniform(), u2 = rng.uniform();
        const double rr = std::sqrt(u1), phi = 2 * M_PI * u2;
        const double lx = rr * std::cos(phi), ly = rr * std::sin(phi),
                     lz = std::sqrt(std::max(0.0, 1 - u1));
        double a[3] = {1, 0, 0};
        if (std::fabs(n[0]) > 0.9) {
            a[0] = 0;
            a[1] = 1;
        }
        double t1[3], t2[3];
        cross(n, a, t1);
        normalize(t1);
        cross(n, t1, t2);
        TestRay b;
        for (int k = 0; k < 3; ++k) {
            b.d[k] = float(lx * t1[k] + ly * t2[k] + lz * n[k]);
            b.o[k] = float(p[k] + n[k] * 1e-4 * diag);
        }
        b.tmax = std::numeric_limits<float>::infinity();
        out.push_back(b);
    }
    for (size_t i = out.size(); i > 1; --i)
        std::swap(out[i - 1], out[rng.below(uint32_t(i))]);
    return out;
}

}  // namespace fpgtest
