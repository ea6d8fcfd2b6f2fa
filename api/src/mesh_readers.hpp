// SPDX-License-Identifier: MIT
// The library's own mesh readers (PLY, OFF) and what they share with
// mesh_io.cpp. Internal: not installed, not exported.
#ifndef FPGRAY_MESH_READERS_HPP
#define FPGRAY_MESH_READERS_HPP

#include <cstddef>
#include <cstdint>
#include <string>

#include "fpgray/mesh.hpp"

namespace fpgray {
namespace detail {

// Throws Error(MeshFormat) with "PATH: WHY".
[[noreturn]] void mesh_fail(const std::string &path, const std::string &why);

// The whole file, or Error(MeshFormat) if it cannot be read.
std::string read_mesh_file(const std::string &path);

// Appends the fan triangles of polygon poly[0..n) with their source.
void add_fan(Mesh &m, const uint32_t *poly, size_t n, uint32_t part, uint32_t face);

// Stanford PLY: ascii, binary_little_endian and binary_big_endian 1.0.
// Reads the vertex element's x, y, z and the face element's vertex_indices
// (or vertex_index) list; every other element and property is skipped.
Mesh load_ply(const std::string &path);

// Object File Format (Geomview): OFF with the optional ST, C and N prefixes
// (their extra vertex values are skipped), ASCII only.
Mesh load_off(const std::string &path);

}  // namespace detail
}  // namespace fpgray

#endif
