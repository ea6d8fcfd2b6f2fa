// SPDX-License-Identifier: MIT
// Test rays: camera rays framing a mesh and one cosine-weighted diffuse
// bounce per camera hit, shuffled, as the thesis' dumps had them.
#ifndef FPGRAY_TEST_RAYS_HPP
#define FPGRAY_TEST_RAYS_HPP

#include <cstdint>
#include <string>
#include <vector>

#include "brute_force.hpp"
#include "fpgray/mesh.hpp"

namespace fpgtest {

struct Camera {
    float eye[3];
    float look[3];
    float up[3] = {0, 1, 0};
    float fov_deg = 45;
};

void mesh_bounds(const fpgray::Mesh &mesh, float lo[3], float hi[3]);

// Outside the mesh, looking at its center from a fixed oblique direction;
// for a closed interior (sponza) the camera stands in the middle.
Camera framing_camera(const fpgray::Mesh &mesh, bool inside = false);

// The camera the tests and examples use for a mesh of shared/scenes: the
// Cornell box from its open front, sponza from inside, others framed.
Camera scene_camera(const std::string &file_name, const fpgray::Mesh &mesh);

std::vector<TestRay> camera_rays(const Camera &cam, int width, int height);

// One bounce per hit of `primary`; hits come from any intersector.
std::vector<TestRay> bounce_rays(const fpgray::Mesh &mesh, const std::vector<TestRay> &primary,
                                 const std::vector<RefHit> &hits, uint64_t seed);

}  // namespace fpgtest

#endif
