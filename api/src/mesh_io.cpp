// SPDX-License-Identifier: MIT
// Mesh input: OBJ through tinyobjloader (it keeps faces in file order
// across groups and materials; assimp's OBJ importer regroups faces by
// material), PLY and OFF through the library's own readers (ply_reader.cpp,
// off_reader.cpp: assimp crashed on malformed ones). Polygons are
// fan-triangulated here, not by the libraries, so primitive ids are
// (polygon order, fan order).
#include "fpgray/mesh.hpp"

#include <tiny_obj_loader.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <memory>

#include "fpgray/error.hpp"
#include "mesh_readers.hpp"

namespace fpgray {
namespace detail {

void mesh_fail(const std::string &path, const std::string &why)
{
    throw Error(ErrorCode::MeshFormat, path + ": " + why);
}

std::string read_mesh_file(const std::string &path)
{
    std::ifstream f(path, std::ios::binary);
    if (!f)
        throw Error(ErrorCode::MeshFormat, path + ": cannot open", errno);
    std::string data((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    if (f.bad())
        throw Error(ErrorCode::MeshFormat, path + ": read error", errno);
    return data;
}

// Triangles of a polygon, with where they came from.
void add_fan(Mesh &m, const uint32_t *poly, size_t n, uint32_t part, uint32_t face)
{
    for (size_t k = 1; k + 1 < n; ++k) {
        m.indices.push_back(poly[0]);
        m.indices.push_back(poly[k]);
        m.indices.push_back(poly[k + 1]);
        m.sources.push_back(Mesh::Source{part, face});
    }
}

}  // namespace detail

namespace {

using detail::add_fan;

[[noreturn]] void fail(const std::string &path, const std::string &why)
{
    detail::mesh_fail(path, why);
}

std::string extension(const std::string &path)
{
    auto dot = path.find_last_of('.');
    if (dot == std::string::npos)
        return "";
    std::string ext = path.substr(dot + 1);
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}

void check_readable(const std::string &path)
{
    std::ifstream f(path, std::ios::binary);
    if (!f)
        throw Error(ErrorCode::MeshFormat, path + ": cannot open", errno);
}

// What tinyobjloader lets through silently: a non-finite or missing vertex
// coordinate becomes 0, faces of fewer than three vertices and line and
// point elements vanish. Checked here, by line, before it parses.
void check_obj_text(const std::string &path)
{
    std::ifstream f(path);
    std::string line;
    for (size_t no = 1; std::getline(f, line); ++no) {
        const char *p = line.c_str();
        while (*p == ' ' || *p == '\t')
            ++p;
        auto at = [&](const std::string &why) {
            fail(path, "line " + std::to_string(no) + ": " + why);
        };
        if ((p[0] == 'l' || p[0] == 'p') && (p[1] == ' ' || p[1] == '\t'))
            at(std::string(p[0] == 'l' ? "a line" : "a point") +
               " element: the card intersects triangles only");
        if (p[0] == 'v' && (p[1] == ' ' || p[1] == '\t')) {
            const char *q = p + 2;
            for (int k = 0; k < 3; ++k) {
                char *end = nullptr;
                const float x = std::strtof(q, &end);
                if (end == q)
                    at("a vertex needs three coordinates");
                if (!std::isfinite(x))
                    at("vertex coordinate " + std::string(q, size_t(end - q)) +
                       " is not a finite number");
                q = end;
            }
        } else if (p[0] == 'f' && (p[1] == ' ' || p[1] == '\t')) {
            size_t n = 0;
            for (const char *q = p + 1; *q;) {
                while (*q == ' ' || *q == '\t' || *q == '\r')
                    ++q;
                if (!*q)
                    break;
                ++n;
                while (*q && *q != ' ' && *q != '\t' && *q != '\r')
                    ++q;
            }
            if (n < 3)
                at("a face needs at least three vertices, this one has " + std::to_string(n));
        }
    }
}

Mesh load_obj(const std::string &path)
{
    check_obj_text(path);
    tinyobj::ObjReaderConfig cfg;
    cfg.triangulate = false;
    cfg.vertex_color = false;
    cfg.mtl_search_path = "";
    tinyobj::ObjReader reader;
    if (!reader.ParseFromFile(path, cfg))
        fail(path, reader.Error().empty() ? "not a readable OBJ file"
                                          : reader.Error());
    Mesh m;
    const auto &verts = reader.GetAttrib().vertices;
    m.positions.assign(verts.begin(), verts.end());
    const size_t nv = m.vertex_count();
    std::vector<uint32_t> poly;
    for (const auto &shape : reader.GetShapes()) {
        const uint32_t part = uint32_t(m.parts.size());
        m.parts.push_back(shape.name);
        uint32_t face = 0;
        size_t at = 0;
        for (unsigned fv : shape.mesh.num_face_vertices) {
            poly.clear();
            for (unsigned k = 0; k < fv; ++k) {
                int vi = shape.mesh.indices[at + k].vertex_index;
                if (vi < 0 || size_t(vi) >= nv)
                    fail(path, "face refers to a vertex that does not exist");
                poly.push_back(uint32_t(vi));
            }
            at += fv;
            add_fan(m, poly.data(), poly.size(), part, face++);
        }
    }
    return m;
}

const char kMeshMagic[8] = {'R', 'T', 'M', 'E', 'S', 'H', '1', '\0'};

Mesh load_bin(const std::string &path)
{
    std::ifstream f(path, std::ios::binary);
    if (!f)
        throw Error(ErrorCode::MeshFormat, path + ": cannot open", errno);
    char magic[8];
    uint32_t nv = 0, nt = 0;
    f.read(magic, 8);
    f.read(reinterpret_cast<char *>(&nv), 4);
    f.read(reinterpret_cast<char *>(&nt), 4);
    if (!f || std::memcmp(magic, kMeshMagic, 8) != 0)
        fail(path, "not an RTMESH1 file");
    f.seekg(0, std::ios::end);
    const auto size = uint64_t(f.tellg());
    if (size != 16 + 12ull * nv + 12ull * nt)
        fail(path, "RTMESH1 size does not match its header");
    f.seekg(16);
    Mesh m;
    m.positions.resize(size_t(nv) * 3);
    m.indices.resize(size_t(nt) * 3);
    f.read(reinterpret_cast<char *>(m.positions.data()), std::streamsize(12ull * nv));
    f.read(reinterpret_cast<char *>(m.indices.data()), std::streamsize(12ull * nt));
    if (!f)
        fail(path, "truncated RTMESH1 file");
    for (uint32_t i : m.indices)
        if (i >= nv)
            fail(path, "triangle refers to a vertex that does not exist");
    for (size_t i = 0; i < m.positions.size(); ++i)
        if (!std::isfinite(m.positions[i]))
            fail(path, "vertex " + std::to_string(i / 3) + " is not finite");
    return m;
}

}  // namespace

Mesh load_mesh(const std::string &path)
{
    check_readable(path);
    const std::string ext = extension(path);
    Mesh m;
    if (ext == "obj")
        m = load_obj(path);
    else if (ext == "ply")
        m = detail::load_ply(path);
    else if (ext == "off")
        m = detail::load_off(path);
    else if (ext == "bin")
        m = load_bin(path);
    else
        fail(path, "unknown mesh format '" + ext + "' (OBJ, PLY, OFF or RTMESH1 .bin)");
    if (m.triangle_count() == 0)
        fail(path, "no triangles");
    return m;
}

void save_mesh_bin(const Mesh &mesh, const std::string &path)
{
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    if (!f)
        throw Error(ErrorCode::System, path + ": cannot create", errno);
    const uint32_t nv = uint32_t(mesh.vertex_count());
    const uint32_t nt = uint32_t(mesh.triangle_count());
    f.write(kMeshMagic, 8);
    f.write(reinterpret_cast<const char *>(&nv), 4);
    f.write(reinterpret_cast<const char *>(&nt), 4);
    f.write(reinterpret_cast<const char *>(mesh.positions.data()), std::streamsize(12ull * nv));
    f.write(reinterpret_cast<const char *>(mesh.indices.data()), std::streamsize(12ull * nt));
    if (!f)
        throw Error(ErrorCode::System, path + ": write failed", errno);
}

}  // namespace fpgray
