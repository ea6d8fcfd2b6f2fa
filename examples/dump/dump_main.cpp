// SPDX-License-Identifier: MIT
// fpgray-dump: reference dumps (shared/scenes/DUMP-FORMAT.md) from any mesh,
// with Embree 3.13 as the reference: camera rays for a W x H image framing
// the mesh (or a given camera), and one cosine-weighted diffuse bounce per
// camera hit, shuffled.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <thread>

#include "cli.hpp"
#include "dump_io.hpp"
#include "fpgray/fpgray.hpp"
#include "tracers.hpp"

using namespace fpgex;

namespace {

const char kUsage[] =
    "usage: fpgray-dump --mesh FILE --out DIR [options]\n"
    "Write DIR/mesh.bin, DIR/primary.rays and DIR/secondary.rays with Embree's hits.\n\n"
    "  --mesh FILE     OBJ, PLY, OFF or RTMESH1 mesh\n"
    "  --out DIR       output directory (created)\n"
    "  --size WxH      image size of the camera rays (default 256x256)\n"
    "  --camera EX,EY,EZ,LX,LY,LZ,FOV   eye, look-at point, vertical field of view\n"
    "                  (default: framing the mesh from outside)\n"
    "  --inside        default camera inside the mesh's bounds (interiors, sponza)\n"
    "  --seed N        seed for the bounces and the shuffle (default 1)\n"
    "  --help\n";


void norm(double v[3])
{
    const double l = std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    for (int k = 0; k < 3; ++k)
        v[k] /= l;
}
void cross(const double a[3], const double b[3], double c[3])
{
    c[0] = a[1] * b[2] - a[2] * b[1];
    c[1] = a[2] * b[0] - a[0] * b[2];
    c[2] = a[0] * b[1] - a[1] * b[0];
}

DumpRecord record(const fpgray::Ray &r, const fpgray::Hit &h)
{
    DumpRecord d{};
    for (int k = 0; k < 3; ++k) {
        d.org[k] = r.org[k];
        d.dir[k] = r.dir[k];
    }
    d.tnear = 0;
    d.tfar = r.tmax;
    d.t = h.hit() ? h.t : INFINITY;
    d.prim = h.hit() ? h.prim_id : 0xffffffffu;
    d.u = h.hit() ? h.u : 0;
    d.v = h.hit() ? h.v : 0;
    return d;
}

}  // namespace

int main(int argc, char **argv)
{
    std::string mesh_file, out;
    int w = 256, h = 256;
    bool inside = false, have_cam = false;
    double cam[7] = {0, 0, 0, 0, 0, 0, 45};
    uint64_t seed = 1;
    Cli cli(argc, argv, "fpgray-dump", kUsage);
    auto die = [&](const std::string &m) { cli.die(m); };
    while (cli.next()) {
        const std::string &a = cli.opt();
        auto val = [&] { return cli.value(); };
        if (a == "--mesh") {
            mesh_file = val();
        } else if (a == "--out") {
            out = val();
        } else if (a == "--size") {
            if (std::sscanf(val(), "%dx%d", &w, &h) != 2 || w < 1 || h < 1 || w > 8192 || h > 8192)
                die("--size needs WxH");
        } else if (a == "--camera") {
            if (std::sscanf(val(), "%lf,%lf,%lf,%lf,%lf,%lf,%lf", &cam[0], &cam[1], &cam[2], &cam[3],
                            &cam[4], &cam[5], &cam[6]) != 7)
                die("--camera needs EX,EY,EZ,LX,LY,LZ,FOV");
            have_cam = true;
        } else if (a == "--inside") {
            inside = true;
        } else if (a == "--seed") {
            seed = std::strtoull(val(), nullptr, 10);
        } else {
            cli.unknown();
        }
    }
    if (mesh_file.empty() || out.empty())
        die("--mesh and --out are required (see --help)");
    try {
        fpgray::Mesh mesh = fpgray::load_mesh(mesh_file);
        if (::mkdir(out.c_str(), 0755) != 0 && errno != EEXIST)
            die(out + ": cannot create directory");
        if (!have_cam) {
            float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
            for (size_t i = 0; i < mesh.vertex_count(); ++i)
                for (int k = 0; k < 3; ++k) {
                    lo[k] = std::min(lo[k], mesh.positions[3 * i + size_t(k)]);
                    hi[k] = std::max(hi[k], mesh.positions[3 * i + size_t(k)]);
                }
            double c[3], r = 0;
            for (int k = 0; k < 3; ++k) {
                c[k] = 0.5 * (double(lo[k]) + hi[k]);
                r += 0.25 * (double(hi[k]) - lo[k]) * (double(hi[k]) - lo[k]);
            }
            r = std::sqrt(r);
            double d[3] = {0.35, 0.45, 1.0};
            norm(d);
            for (int k = 0; k < 3; ++k) {
                cam[k] = inside ? c[k] : c[k] + 2.2 * r * d[k];
                cam[3 + k] = c[k];
            }
            if (inside) {
                cam[3] = c[0] + r;
                cam[1] = cam[4] = lo[1] + 0.3 * (double(hi[1]) - lo[1]);
                cam[6] = 70;
            }
        }
        auto embree = make_embree_tracer(mesh, std::max(1u, std::thread::hardware_concurrency()));
        double fwd[3] = {cam[3] - cam[0], cam[4] - cam[1], cam[5] - cam[2]}, upv[3] = {0, 1, 0},
               right[3], up[3];
        norm(fwd);
        cross(fwd, upv, right);
        norm(right);
        cross(right, fwd, up);
        const double th = std::tan(cam[6] * M_PI / 360.0), aspect = double(w) / h;
        std::vector<fpgray::Ray> prim(size_t(w) * size_t(h));
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const double sx = (2 * (x + 0.5) / w - 1) * th * aspect, sy = (1 - 2 * (y + 0.5) / h) * th;
                double d[3];
                for (int k = 0; k < 3; ++k)
                    d[k] = fwd[k] + sx * right[k] + sy * up[k];
                norm(d);
                fpgray::Ray &r = prim[size_t(y) * size_t(w) + size_t(x)];
                for (int k = 0; k < 3; ++k) {
                    r.org[k] = float(cam[k]);
                    r.dir[k] = float(d[k]);
                }
                r.tmax = INFINITY;
            }
        std::vector<fpgray::Hit> hits;
        embree->intersect(prim, hits);
        RayFile pf;
        pf.kind = 0;
        pf.width = uint32_t(w);
        pf.height = uint32_t(h);
        for (size_t i = 0; i < prim.size(); ++i)
            pf.records.push_back(record(prim[i], hits[i]));

        // one cosine-weighted bounce per camera hit
        std::mt19937_64 rng(seed);
        std::uniform_real_distribution<double> uni(0, 1);
        double diag = 0;
        {
            float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
            for (size_t i = 0; i < mesh.vertex_count(); ++i)
                for (int k = 0; k < 3; ++k) {
                    lo[k] = std::min(lo[k], mesh.positions[3 * i + size_t(k)]);
                    hi[k] = std::max(hi[k], mesh.positions[3 * i + size_t(k)]);
                }
            for (int k = 0; k < 3; ++k)
                diag = std::max(diag, double(hi[k]) - lo[k]);
        }
        std::vector<fpgray::Ray> sec;
        for (size_t i = 0; i < prim.size(); ++i) {
            if (!hits[i].hit())
                continue;
            const float *p0 = mesh.vertex(hits[i].prim_id, 0), *p1 = mesh.vertex(hits[i].prim_id, 1),
                        *p2 = mesh.vertex(hits[i].prim_id, 2);
            double e1[3], e2[3], n[3], a[3] = {1, 0, 0}, t1[3], t2[3];
            for (int k = 0; k < 3; ++k) {
                e1[k] = double(p1[k]) - p0[k];
                e2[k] = double(p2[k]) - p0[k];
            }
            cross(e1, e2, n);
            norm(n);
            if (n[0] * prim[i].dir[0] + n[1] * prim[i].dir[1] + n[2] * prim[i].dir[2] > 0)
                for (double &c : n)
                    c = -c;
            if (std::fabs(n[0]) > 0.9)
                a[0] = 0, a[1] = 1;
            cross(n, a, t1);
            norm(t1);
            cross(n, t1, t2);
            const double u1 = uni(rng), u2 = uni(rng), rr = std::sqrt(u1), phi = 2 * M_PI * u2;
            const double lx = rr * std::cos(phi), ly = rr * std::sin(phi), lz = std::sqrt(1 - u1);
            fpgray::Ray b;
            for (int k = 0; k < 3; ++k) {
                const double p = prim[i].org[k] + double(hits[i].t) * prim[i].dir[k];
                b.org[k] = float(p + n[k] * 1e-4 * diag);
                b.dir[k] = float(lx * t1[k] + ly * t2[k] + lz * n[k]);
            }
            b.tmax = INFINITY;
            sec.push_back(b);
        }
        std::shuffle(sec.begin(), sec.end(), rng);
        embree->intersect(sec, hits);
        RayFile sf;
        sf.kind = 1;
        for (size_t i = 0; i < sec.size(); ++i)
            sf.records.push_back(record(sec[i], hits[i]));

        fpgray::save_mesh_bin(mesh, out + "/mesh.bin");
        write_rays(out + "/primary.rays", pf);
        write_rays(out + "/secondary.rays", sf);
        std::printf("%s: %zu triangles; primary.rays %zu rays, secondary.rays %zu rays (Embree reference)\n",
                    out.c_str(), mesh.triangle_count(), pf.records.size(), sf.records.size());
    } catch (const std::exception &e) {
        die(e.what());
    }
    return 0;
}
