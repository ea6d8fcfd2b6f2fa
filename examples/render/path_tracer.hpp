// SPDX-License-Identifier: MIT
// A wavefront path tracer (the thesis' "pbrt-fpgray part 2", 6.2.3): all
// camera rays of the image in one batch, then all rays of each bounce, and
// all shadow rays through the occlusion query. Diffuse materials, an area
// light or sun and sky, Russian roulette. Random numbers are a hash of
// (seed, pixel, sample, depth, dimension), so the image depends only on the
// intersection results, not on the backend or batch order.
#ifndef FPGRAY_RENDER_PATH_TRACER_HPP
#define FPGRAY_RENDER_PATH_TRACER_HPP

#include <cstdint>
#include <functional>
#include <vector>

#include "fpgray/mesh.hpp"
#include "tracers.hpp"

namespace fpgex {

struct Camera {
    float eye[3], look[3], up[3] = {0, 1, 0};
    float fov_deg = 40;
};

struct RectLight {  // a one-sided rectangle corner + two edges, facing -y
    float corner[3], edge_u[3], edge_v[3];
    float emission[3];
};

struct SceneDesc {
    fpgray::Mesh mesh;
    std::vector<uint8_t> material;       // per triangle: index into albedo
    std::vector<std::array<float, 3>> albedo;
    Camera camera;
    bool has_rect_light = false;
    RectLight rect;
    bool has_sun = false;
    float sun_dir[3] = {0, 1, 0};        // towards the sun
    float sun_irradiance[3] = {0, 0, 0};
    float sky[3] = {0, 0, 0};            // radiance of escaping rays
};

struct RenderSettings {
    int width = 320, height = 320;
    int spp = 16;
    int max_depth = 5;
    uint64_t seed = 1;
};

struct RenderStats {
    uint64_t camera_rays = 0, bounce_rays = 0, shadow_rays = 0;
    double seconds = 0, trace_seconds = 0;
    uint64_t total() const { return camera_rays + bounce_rays + shadow_rays; }
};

// Linear RGB, width * height * 3, rows top to bottom. progress(fraction,
// rays so far) is called after every batch.
std::vector<float> render(Tracer &tracer, const SceneDesc &scene, const RenderSettings &s,
                          RenderStats &stats,
                          const std::function<void(double, double)> &progress = {});

// Tone map (clamp, sRGB-like gamma 2.2) to 8-bit RGB.
std::vector<uint8_t> to_rgb8(const std::vector<float> &img);

}  // namespace fpgex

#endif
