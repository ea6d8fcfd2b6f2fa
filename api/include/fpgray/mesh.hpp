// SPDX-License-Identifier: MIT
// Triangle meshes for the scene compiler, the tests and the examples.
#ifndef FPGRAY_MESH_HPP
#define FPGRAY_MESH_HPP

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fpgray/api.hpp"

namespace fpgray {

// An indexed triangle mesh in world space. Triangle i is
// positions[indices[3i..3i+2]]; its index i is its primitive id.
struct Mesh {
    std::vector<float> positions;   // x, y, z per vertex
    std::vector<uint32_t> indices;  // 3 per triangle

    // Where triangle i came from: the part (an OBJ object or group, a mesh
    // of a PLY/OFF file) and the face of that part it was fanned from, so a
    // renderer finds its material. Empty for a mesh made by hand: then
    // source(i) is part 0, face i.
    struct Source {
        uint32_t part;
        uint32_t face;
    };
    std::vector<std::string> parts;  // part names, in file order
    std::vector<Source> sources;     // per triangle, or empty
    Source source(size_t t) const
    {
        return sources.empty() ? Source{0, uint32_t(t)} : sources[t];
    }

    size_t vertex_count() const { return positions.size() / 3; }
    size_t triangle_count() const { return indices.size() / 3; }
    // Vertex k (0..2) of triangle t.
    const float *vertex(size_t t, int k) const {
        return &positions[3 * size_t(indices[3 * t + size_t(k)])];
    }
};

// Load OBJ, PLY or OFF (by extension, case-insensitive), or a dump's
// mesh.bin (RTMESH1, shared/scenes/DUMP-FORMAT.md). Polygons are
// fan-triangulated in file order, so primitive ids follow the file.
// Throws fpgray::Error (code MeshFormat) with the file name and the reason.
FPGRAY_API Mesh load_mesh(const std::string &path);

// Write a mesh as RTMESH1.
FPGRAY_API void save_mesh_bin(const Mesh &mesh, const std::string &path);

}  // namespace fpgray

#endif
