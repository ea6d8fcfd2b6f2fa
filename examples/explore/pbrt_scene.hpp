// SPDX-License-Identifier: MIT
// The geometry of a pbrt-v3 scene file as one world-space mesh: the shapes
// "plymesh" and "trianglemesh" under the transformations in force at each
// (Transform, ConcatTransform, Translate, Scale, Rotate, Identity,
// AttributeBegin/End, TransformBegin/End, WorldBegin), Include followed.
// Everything else (materials, lights, media) is skipped: it never changes
// which triangle a ray hits. Enough for the thesis' test scenes in
// shared/scenes/pbrt-v3; not a general pbrt parser.
#ifndef FPGRAY_EXAMPLES_PBRT_SCENE_HPP
#define FPGRAY_EXAMPLES_PBRT_SCENE_HPP

#include <string>

#include "fpgray/mesh.hpp"

namespace fpgex {

struct PbrtScene {
    fpgray::Mesh mesh;
    size_t shapes = 0;
    // the LookAt camera, if the file has one
    float eye[3] = {0, 0, 0}, look[3] = {0, 0, 1}, up[3] = {0, 1, 0};
    float fov = 90;
};

// Throws std::runtime_error naming the file and the reason.
PbrtScene load_pbrt_scene(const std::string &path);

}  // namespace fpgex

#endif
