// SPDX-License-Identifier: MIT
// fpgray-render: the batched path tracer. Renders a mesh to PNG on the
// FPGRay card (any device) or on Embree, or both side by side.
#include <sys/stat.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include "cli.hpp"
#include "fpgray/fpgray.hpp"
#include "path_tracer.hpp"
#include "png_writer.hpp"
#include "progress.hpp"

using namespace fpgex;

namespace {

const char kUsage[] =
    "usage: fpgray-render [options]\n"
    "Render a mesh with a wavefront path tracer on the FPGRay card.\n\n"
    "  --mesh FILE       OBJ, PLY, OFF or RTMESH1 mesh (default: the Stanford bunny\n"
    "                    in the Cornell box from the scenes directory)\n"
    "  --scenes DIR      where the default scene's meshes are (default: " FPGRAY_SCENES_DIR ")\n"
    "  --size WxH        image size (default 320x320)\n"
    "  --spp N           samples per pixel (default 16)\n"
    "  --max-depth N     bounces (default 5)\n"
    "  --seed N          random seed (default 1)\n"
    "  --device NAME     emu, /dev/fpgray0, ... (default: $FPGRAY_DEVICE, a card, or emu)\n"
    "  --backend B       fpgray (default) or embree\n"
    "  --compare         render with both backends; report speed and image difference\n"
    "  --out FILE.png    output (default render.png; --compare adds -embree.png)\n"
    "  --quiet           no progress bar\n"
    "  --max-diff F      with --compare: fail (exit 1) if more than a fraction F of\n"
    "                    the image channels differ by more than 1 of 255\n"
    "  --help            this text\n";

int to_int(const Cli &cli, const char *v, int lo, int hi)
{
    char *end = nullptr;
    long x = std::strtol(v, &end, 10);
    if (!*v || *end || x < lo || x > hi)
        cli.die(cli.opt() + " needs a whole number from " + std::to_string(lo) + " to " +
                std::to_string(hi));
    return int(x);
}

void make_parent_dirs(const std::string &path)
{
    for (size_t at = path.find('/', 1); at != std::string::npos; at = path.find('/', at + 1))
        ::mkdir(path.substr(0, at).c_str(), 0755);
}

// The bunny, scaled to stand on the floor of the Cornell box.
SceneDesc cornell_bunny(const std::string &dir)
{
    SceneDesc sc;
    sc.mesh = fpgray::load_mesh(dir + "/cornell_box.obj");
    const size_t box_tris = sc.mesh.triangle_count();
    fpgray::Mesh bunny = fpgray::load_mesh(dir + "/stanford-bunny.obj");
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (size_t i = 0; i < bunny.vertex_count(); ++i)
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], bunny.positions[3 * i + size_t(k)]);
            hi[k] = std::max(hi[k], bunny.positions[3 * i + size_t(k)]);
        }
    const float scale = 200.0f / (hi[1] - lo[1]);
    const uint32_t base = uint32_t(sc.mesh.vertex_count());
    for (size_t i = 0; i < bunny.vertex_count(); ++i) {
        const float *p = &bunny.positions[3 * i];
        // face the camera (at -z): turn 180 degrees about y
        sc.mesh.positions.push_back(186.0f - (p[0] - 0.5f * (lo[0] + hi[0])) * scale);
        sc.mesh.positions.push_back(165.0f + (p[1] - lo[1]) * scale);  // on the short block
        sc.mesh.positions.push_back(169.0f - (p[2] - 0.5f * (lo[2] + hi[2])) * scale);
    }
    for (uint32_t ix : bunny.indices)
        sc.mesh.indices.push_back(base + ix);
    // materials by the box's face order: floor, ceiling, back, green, red walls
    sc.albedo = {{0.73f, 0.73f, 0.73f}, {0.12f, 0.45f, 0.15f}, {0.63f, 0.065f, 0.05f},
                 {0.80f, 0.78f, 0.72f}};
    sc.material.assign(sc.mesh.triangle_count(), 0);
    for (size_t t = 10; t < 12 && t < box_tris; ++t)
        sc.material[t] = 1;  // green wall (x = 0, on the right)
    for (size_t t = 12; t < 14 && t < box_tris; ++t)
        sc.material[t] = 2;  // red wall (x = 556, on the left)
    for (size_t t = box_tris; t < sc.mesh.triangle_count(); ++t)
        sc.material[t] = 3;
    sc.camera = Camera{{278, 273, -800}, {278, 273, 0}, {0, 1, 0}, 39.3f};
    sc.has_rect_light = true;
    sc.rect = RectLight{{213, 548.7f, 227}, {130, 0, 0}, {0, 0, 105}, {27.f, 19.f, 6.5f}};
    return sc;
}

// Any other mesh: framed from outside, under sun and sky.
SceneDesc generic(const std::string &file)
{
    SceneDesc sc;
    sc.mesh = fpgray::load_mesh(file);
    float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
    for (size_t i = 0; i < sc.mesh.vertex_count(); ++i)
        for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], sc.mesh.positions[3 * i + size_t(k)]);
            hi[k] = std::max(hi[k], sc.mesh.positions[3 * i + size_t(k)]);
        }
    float c[3], r = 0;
    for (int k = 0; k < 3; ++k) {
        c[k] = 0.5f * (lo[k] + hi[k]);
        r += 0.25f * (hi[k] - lo[k]) * (hi[k] - lo[k]);
    }
    r = std::sqrt(r);
    const bool inside = file.find("sponza") != std::string::npos;
    if (inside) {
        sc.camera = Camera{{lo[0] + 0.15f * (hi[0] - lo[0]), lo[1] + 0.25f * (hi[1] - lo[1]), c[2]},
                           {c[0], lo[1] + 0.35f * (hi[1] - lo[1]), c[2]}, {0, 1, 0}, 65};
    } else {
        const float d[3] = {0.3f, 0.35f, 0.89f};
        sc.camera = Camera{{c[0] + 2.4f * r * d[0], c[1] + 2.4f * r * d[1], c[2] + 2.4f * r * d[2]},
                           {c[0], c[1], c[2]}, {0, 1, 0}, 40};
    }
    sc.albedo = {{0.7f, 0.7f, 0.7f}};
    sc.has_sun = true;
    const double s[3] = {0.35, 1.0, 0.25}, l = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
    for (int k = 0; k < 3; ++k)
        sc.sun_dir[k] = float(s[k] / l);
    sc.sun_irradiance[0] = 2.6f, sc.sun_irradiance[1] = 2.4f, sc.sun_irradiance[2] = 2.1f;
    sc.sky[0] = 0.45f, sc.sky[1] = 0.55f, sc.sky[2] = 0.75f;
    return sc;
}

struct Run {
    std::vector<float> img;
    RenderStats stats;
    std::string name;
};

Run run(Tracer &tr, const SceneDesc &sc, const RenderSettings &s, bool quiet)
{
    Run r;
    r.name = tr.name();
    Progress bar(r.name, !quiet);
    r.img = render(tr, sc, s, r.stats, [&](double f, double rays) { bar.update(f, rays); });
    bar.done(double(r.stats.total()));
    return r;
}

void summary(const Run &r)
{
    std::printf("%-22s camera %9llu  bounce %9llu  shadow %9llu  rays, %7.2f s (tracing %6.2f s), "
                "%6.2f Mrays/s\n",
                r.name.c_str(), (unsigned long long)r.stats.camera_rays,
                (unsigned long long)r.stats.bounce_rays, (unsigned long long)r.stats.shadow_rays,
                r.stats.seconds, r.stats.trace_seconds,
                double(r.stats.total()) / r.stats.trace_seconds / 1e6);
}

}  // namespace

int main(int argc, char **argv)
{
    RenderSettings s;
    std::string mesh, scenes = FPGRAY_SCENES_DIR, device, backend = "fpgray", out = "render.png";
    bool compare = false, quiet = false;
    double max_diff = -1;
    Cli cli(argc, argv, "fpgray-render", kUsage);
    auto die = [&](const std::string &m) { cli.die(m); };
    while (cli.next()) {
        const std::string &a = cli.opt();
        auto val = [&] { return cli.value(); };
        if (a == "--mesh") {
            mesh = val();
        } else if (a == "--scenes") {
            scenes = val();
        } else if (a == "--size") {
            const std::string v = val();
            if (std::sscanf(v.c_str(), "%dx%d", &s.width, &s.height) != 2 || s.width < 1 ||
                s.height < 1 || s.width > 16384 || s.height > 16384)
                die("--size needs WxH, e.g. 320x240");
        } else if (a == "--spp") {
            s.spp = to_int(cli, val(), 1, 65536);
        } else if (a == "--max-depth") {
            s.max_depth = to_int(cli, val(), 0, 64);
        } else if (a == "--seed") {
            s.seed = uint64_t(to_int(cli, val(), 0, 1 << 30));
        } else if (a == "--device") {
            device = val();
        } else if (a == "--backend") {
            backend = val();
            if (backend != "fpgray" && backend != "embree")
                die("--backend is fpgray or embree");
        } else if (a == "--compare") {
            compare = true;
        } else if (a == "--out") {
            out = val();
        } else if (a == "--max-diff") {
            max_diff = std::atof(val());
        } else if (a == "--quiet") {
            quiet = true;
        } else {
            cli.unknown();
        }
    }
    try {
        SceneDesc sc = mesh.empty() ? cornell_bunny(scenes) : generic(mesh);
        // open the card first: a bad device is the whole message
        std::unique_ptr<Tracer> card;
        if (compare || backend == "fpgray")
            card = make_fpgray_tracer(sc.mesh, device);
        std::printf("scene: %zu triangles, %dx%d, %d spp, max depth %d\n",
                    sc.mesh.triangle_count(), s.width, s.height, s.spp, s.max_depth);
        make_parent_dirs(out);
        const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
        std::vector<Run> runs;
        if (card) {
            runs.push_back(run(*card, sc, s, quiet));
            write_png(out, s.width, s.height, to_rgb8(runs.back().img));
            std::printf("wrote %s\n", out.c_str());
        }
        if (compare || backend == "embree") {
            auto tr = make_embree_tracer(sc.mesh, threads);
            runs.push_back(run(*tr, sc, s, quiet));
            std::string eo = out;
            if (compare) {
                const size_t dot = eo.rfind(".png");
                eo = (dot == std::string::npos ? eo : eo.substr(0, dot)) + "-embree.png";
            }
            write_png(eo, s.width, s.height, to_rgb8(runs.back().img));
            std::printf("wrote %s\n", eo.c_str());
        }
        for (const auto &r : runs)
            summary(r);
        if (runs.size() == 2) {
            const auto a = to_rgb8(runs[0].img), b = to_rgb8(runs[1].img);
            size_t differ = 0;
            double sum = 0;
            int maxd = 0;
            for (size_t i = 0; i < a.size(); ++i) {
                const int d = std::abs(int(a[i]) - int(b[i]));
                differ += d > 1;
                sum += d;
                maxd = std::max(maxd, d);
            }
            std::printf("fpgray vs embree: %.3fx the speed (tracing, %u threads each); images: "
                        "mean |diff| %.4f of 255, %zu of %zu channels differ by more than 1, max %d\n",
                        runs[1].stats.trace_seconds / runs[0].stats.trace_seconds, threads,
                        sum / double(a.size()), differ, a.size(), maxd);
            // the backends differ only where their triangle tests disagree
            // (ties on shared edges, grazing rays): a few paths, not pixels
            if (max_diff >= 0 && double(differ) > max_diff * double(a.size())) {
                std::fprintf(stderr, "fpgray-render: images differ more than allowed\n");
                return 1;
            }
        }
    } catch (const std::exception &e) {
        die(e.what());
    }
    return 0;
}
