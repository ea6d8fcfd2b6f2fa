// SPDX-License-Identifier: MIT
// The library's own PLY and OFF readers (api/src/ply_reader.cpp,
// off_reader.cpp) against two independent oracles:
//   - assimp (Debian's 5.2.5, the loader they replace) on every good PLY
//     mesh of ../shared/scenes (the 77 meshes of the pbrt-v3 scenes) and on
//     the OBJ scenes written as PLY (ascii, binary little and big endian)
//     and OFF by this test's own writer: the same triangles, vertex for
//     vertex, in the same order;
//   - the OBJ the files were written from (read by tinyobjloader): the same
//     indices, the same floats bit for bit, the same face of every triangle;
// and on malformed files: the fuzzer's reproducers that crashed, leaked and
// hung assimp (tests/fuzz/corpus/mesh_loader), and one file per check of the readers, each refused with
// fpgray::Error(MeshFormat) naming what is wrong, quickly.
#include <assimp/cimport.h>
#include <assimp/scene.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "fpgray/error.hpp"
#include "fpgray/mesh.hpp"

namespace {

const std::string kScenes = FPGRAY_SCENES_DIR;
const std::string kFindings = FPGRAY_FUZZ_FINDINGS_DIR;

std::string temp_path(const std::string &name)
{
    const char *t = getenv("TMPDIR");
    return std::string(t && *t ? t : "/tmp") + "/fpgray-mesh-" + std::to_string(getpid()) +
           "-" + name;
}

void write_file(const std::string &path, const std::string &bytes)
{
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f.write(bytes.data(), std::streamsize(bytes.size()));
    ASSERT_TRUE(f.good()) << path;
}

// Triangle soup: 9 floats per triangle, as the card sees the mesh.
std::vector<float> soup(const fpgray::Mesh &m)
{
    std::vector<float> s;
    for (size_t t = 0; t < m.triangle_count(); ++t)
        for (int k = 0; k < 3; ++k)
            s.insert(s.end(), m.vertex(t, k), m.vertex(t, k) + 3);
    return s;
}

// What assimp reads, fan-triangulated in face order (no post-processing,
// as the library used it before): the oracle's triangle soup.
std::vector<float> assimp_soup(const std::string &path, std::string &error)
{
    std::unique_ptr<const aiScene, void (*)(const aiScene *)> scene(
        aiImportFile(path.c_str(), 0), aiReleaseImport);
    std::vector<float> s;
    if (!scene) {
        error = aiGetErrorString();
        return s;
    }
    for (unsigned i = 0; i < scene->mNumMeshes; ++i) {
        const aiMesh *am = scene->mMeshes[i];
        for (unsigned f = 0; f < am->mNumFaces; ++f) {
            const aiFace &face = am->mFaces[f];
            for (unsigned k = 1; k + 1 < face.mNumIndices; ++k)
                for (unsigned c : {0u, k, k + 1}) {
                    const aiVector3D &p = am->mVertices[face.mIndices[c]];
                    s.insert(s.end(), {p.x, p.y, p.z});
                }
        }
    }
    return s;
}

// The number of floats of two soups more than `ulps` apart (0: bit for bit).
size_t soup_differences(const std::vector<float> &a, const std::vector<float> &b,
                        int ulps = 0)
{
    size_t d = 0;
    for (size_t i = 0; i < a.size() && i < b.size(); ++i) {
        float lo = std::min(a[i], b[i]);
        const float hi = std::max(a[i], b[i]);
        for (int k = 0; k < ulps && lo < hi; ++k)
            lo = std::nextafter(lo, hi);
        d += std::memcmp(&lo, &hi, sizeof(float)) != 0;
    }
    return d;
}

// The polygons of a loaded mesh, from its sources (fans in file order).
std::vector<std::vector<uint32_t>> polygons(const fpgray::Mesh &m)
{
    std::vector<std::vector<uint32_t>> polys;
    for (size_t t = 0; t < m.triangle_count(); ++t) {
        const auto s = m.source(t);
        const bool same = t > 0 && m.source(t - 1).part == s.part &&
                          m.source(t - 1).face == s.face;
        if (same) {
            polys.back().push_back(m.indices[3 * t + 2]);
        } else {
            polys.push_back({m.indices[3 * t], m.indices[3 * t + 1], m.indices[3 * t + 2]});
        }
    }
    return polys;
}

// --- this test's own writers (the PLY 1.0 and Geomview OFF layouts) ------

template <typename T>
void put(std::string &out, T v, bool big)
{
    unsigned char b[sizeof(T)];
    std::memcpy(b, &v, sizeof(T));
    for (size_t k = 0; k < sizeof(T); ++k)
        out.push_back(char(b[big ? sizeof(T) - 1 - k : k]));
}

std::string float_text(float v)
{
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.9g", double(v));  // round-trips a float
    return buf;
}

enum class Ply { Ascii, Little, Big };

// Vertices get a normal and a colour besides x, y, z (skipped by the reader);
// the big-endian file stores coordinates as doubles, the little-endian one
// puts z before y. With `markers`, an extra element with a list sits
// between vertices and faces: valid PLY, but assimp 5.2.5 dies with SIGSEGV
// on such a binary file and reads every face after it as empty in an ASCII
// one, so those files are checked against the OBJ only.
std::string write_ply(const fpgray::Mesh &m, const std::vector<std::vector<uint32_t>> &polys,
                      Ply kind, bool with_markers)
{
    const bool big = kind == Ply::Big;
    std::string out = "ply\nformat ";
    out += kind == Ply::Ascii ? "ascii" : big ? "binary_big_endian" : "binary_little_endian";
    out += " 1.0\ncomment written by test_mesh_readers\n";
    out += "element vertex " + std::to_string(m.vertex_count()) + "\n";
    if (big)
        out += "property double x\nproperty double y\nproperty double z\n";
    else if (kind == Ply::Little)
        out += "property float x\nproperty float z\nproperty float y\n";
    else
        out += "property float x\nproperty float y\nproperty float z\n";
    out += "property float nx\nproperty uchar red\n";
    const int markers = with_markers ? 2 : 0;
    if (markers)
        out += "element marker 2\nproperty list uchar short tags\nproperty int id\n";
    out += "element face " + std::to_string(polys.size()) + "\n";
    out += "property uchar flags\nproperty list uchar " +
           std::string(big ? "uint" : "int") + " vertex_indices\n";
    out += "end_header\n";
    for (size_t v = 0; v < m.vertex_count(); ++v) {
        const float *p = &m.positions[3 * v];
        if (kind == Ply::Ascii) {
            out += float_text(p[0]) + " " + float_text(p[1]) + " " + float_text(p[2]) +
                   " 0.5 " + std::to_string(v % 256) + "\n";
        } else if (big) {
            for (int k = 0; k < 3; ++k)
                put(out, double(p[k]), true);
            put(out, 0.5f, true);
            out.push_back(char(v % 256));
        } else {
            put(out, p[0], false);
            put(out, p[2], false);
            put(out, p[1], false);
            put(out, 0.5f, false);
            out.push_back(char(v % 256));
        }
    }
    for (int mk = 0; mk < markers; ++mk) {
        if (kind == Ply::Ascii) {
            out += "2 -7 9 " + std::to_string(mk) + "\n";
        } else {
            out.push_back(2);
            put(out, int16_t(-7), big);
            put(out, int16_t(9), big);
            put(out, int32_t(mk), big);
        }
    }
    for (const auto &poly : polys) {
        if (kind == Ply::Ascii) {
            out += "1 " + std::to_string(poly.size());
            for (uint32_t i : poly)
                out += " " + std::to_string(i);
            out += "\n";
        } else {
            out.push_back(1);
            out.push_back(char(poly.size()));
            for (uint32_t i : poly)
                put(out, i, big);
        }
    }
    return out;
}

// COFF: a colour per vertex and per face, comments, counts on their own line.
std::string write_off(const fpgray::Mesh &m, const std::vector<std::vector<uint32_t>> &polys)
{
    std::string out = "COFF\n# written by test_mesh_readers\n\n";
    out += std::to_string(m.vertex_count()) + " " + std::to_string(polys.size()) + " 0\n";
    for (size_t v = 0; v < m.vertex_count(); ++v) {
        const float *p = &m.positions[3 * v];
        out += float_text(p[0]) + " " + float_text(p[1]) + " " + float_text(p[2]) +
               " 255 128 0 255\n";
    }
    for (const auto &poly : polys) {
        out += std::to_string(poly.size());
        for (uint32_t i : poly)
            out += " " + std::to_string(i);
        out += "  # face\n";
    }
    return out;
}

// --- the scenes written as PLY and OFF ------------------------------------

class WrittenFromObj : public ::testing::TestWithParam<const char *> {};

TEST_P(WrittenFromObj, EveryEncodingGivesTheObjsTrianglesAndAssimpsToo)
{
    const std::string obj = kScenes + "/" + GetParam();
    const fpgray::Mesh ref = fpgray::load_mesh(obj);
    const auto polys = polygons(ref);
    const auto ref_soup = soup(ref);
    struct File {
        const char *name;
        std::string bytes;
        bool assimp_reads_it;
    } const files[] = {
        {"ascii.ply", write_ply(ref, polys, Ply::Ascii, false), true},
        {"little.ply", write_ply(ref, polys, Ply::Little, false), true},
        {"big.ply", write_ply(ref, polys, Ply::Big, false), true},
        {"ascii-markers.ply", write_ply(ref, polys, Ply::Ascii, true), false},
        {"little-markers.ply", write_ply(ref, polys, Ply::Little, true), false},
        {"big-markers.ply", write_ply(ref, polys, Ply::Big, true), false},
        {"colour.off", write_off(ref, polys), true},
    };
    for (const auto &f : files) {
        SCOPED_TRACE(f.name);
        const std::string path = temp_path(f.name);
        write_file(path, f.bytes);
        const fpgray::Mesh m = fpgray::load_mesh(path);
        // against the OBJ: indices, floats and faces exactly
        ASSERT_EQ(m.indices, ref.indices);
        ASSERT_EQ(m.positions.size(), ref.positions.size());
        EXPECT_EQ(std::memcmp(m.positions.data(), ref.positions.data(),
                              ref.positions.size() * sizeof(float)),
                  0);
        ASSERT_EQ(m.sources.size(), ref.triangle_count());
        size_t poly = 0;
        for (size_t t = 0; t < m.triangle_count(); ++t) {
            if (t > 0 && (ref.source(t).face != ref.source(t - 1).face ||
                          ref.source(t).part != ref.source(t - 1).part))
                ++poly;
            ASSERT_EQ(m.sources[t].face, poly) << "triangle " << t;
            ASSERT_EQ(m.sources[t].part, 0u);
        }
        // against assimp: the same soup, bit for bit from binary files; from
        // text within one ulp, as assimp's own fast_atof is not correctly
        // rounded (129 of the bunny's 625,059 ASCII floats are an ulp off,
        // while this reader gives the OBJ's floats exactly, as checked above)
        if (!f.assimp_reads_it) {
            std::remove(path.c_str());
            continue;
        }
        std::string error;
        const auto theirs = assimp_soup(path, error);
        ASSERT_TRUE(error.empty()) << error;
        ASSERT_EQ(theirs.size(), ref_soup.size());
        const bool text = f.name != std::string("little.ply") && f.name != std::string("big.ply");
        EXPECT_EQ(soup_differences(soup(m), theirs, text ? 1 : 0), 0u);
        std::remove(path.c_str());
    }
}

INSTANTIATE_TEST_SUITE_P(Scenes, WrittenFromObj,
                         ::testing::Values("cornell_box.obj", "teapot.obj",
                                           "stanford-bunny.obj", "sponza-dabrovic.obj"),
                         [](const auto &p) {
                             std::string n = p.param;
                             n = n.substr(0, n.find('.'));
                             for (char &c : n)
                                 if (c == '-')
                                     c = '_';
                             return n;
                         });

// --- pbrt-v3's meshes: binary little-endian PLY written by other tools ----

std::vector<std::string> pbrt_meshes()
{
    std::vector<std::string> out;
    for (const char *scene : {"bathroom", "coffee-splash"}) {
        const std::string dir = kScenes + "/pbrt-v3/" + scene + "/geometry";
        std::unique_ptr<DIR, int (*)(DIR *)> d(opendir(dir.c_str()), closedir);
        if (!d)
            continue;
        while (const dirent *e = readdir(d.get())) {
            const std::string n = e->d_name;
            if (n.size() > 4 && n.compare(n.size() - 4, 4, ".ply") == 0)
                out.push_back(dir + "/" + n);
        }
    }
    return out;
}

TEST(PbrtMeshes, EveryOneAsAssimpReadsIt)
{
    const auto files = pbrt_meshes();
    ASSERT_EQ(files.size(), 77u) << "../shared/scenes/pbrt-v3 has 68 + 9 PLY meshes";
    size_t triangles = 0;
    for (const auto &path : files) {
        SCOPED_TRACE(path);
        const fpgray::Mesh m = fpgray::load_mesh(path);
        std::string error;
        const auto theirs = assimp_soup(path, error);
        ASSERT_TRUE(error.empty()) << error;
        const auto ours = soup(m);
        ASSERT_EQ(ours.size(), theirs.size());
        EXPECT_EQ(soup_differences(ours, theirs), 0u);
        for (uint32_t i : m.indices)
            ASSERT_LT(i, m.vertex_count());
        triangles += m.triangle_count();
    }
    // the scenes' README: 449,049 (bathroom) + 298,912 (coffee, quads split)
    EXPECT_EQ(triangles, 449049u + 298912u);
}

// --- malformed files --------------------------------------------------------

// The message of the refusal; fails the test if the file loads, if anything
// but Error(MeshFormat) escapes, or if it takes longer than a second.
std::string refusal(const std::string &name, const std::string &bytes)
{
    const std::string path = temp_path(name);
    write_file(path, bytes);
    const auto t0 = std::chrono::steady_clock::now();
    std::string what;
    try {
        fpgray::load_mesh(path);
        ADD_FAILURE() << name << " loaded";
    } catch (const fpgray::Error &e) {
        EXPECT_EQ(e.code(), fpgray::ErrorCode::MeshFormat);
        what = e.what();
    }
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(s, 1.0) << name << " took " << s << " s to refuse";
    std::remove(path.c_str());
    return what;
}

std::string read_bytes(const std::string &path)
{
    std::ifstream f(path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

// tests/fuzz/corpus/mesh_loader: the first byte chose the format (1 = PLY,
// 2 = OFF)
TEST(FuzzFindings, WhatBrokeAssimpIsRefusedWithAReason)
{
    struct Finding {
        const char *file, *ext, *says;
    } const findings[] = {
        {"assimp-off-segv", "off", "line "},
        {"assimp-ply-leak", "ply", "is not a number"},
        {"assimp-ply-hang", "ply", "element line must be"},
    };
    for (const auto &f : findings) {
        const std::string bytes = read_bytes(kFindings + "/" + f.file);
        ASSERT_GT(bytes.size(), 1u) << f.file;
        const std::string what = refusal(std::string(f.file) + "." + f.ext, bytes.substr(1));
        EXPECT_NE(what.find(f.says), std::string::npos) << f.file << ": " << what;
    }
}

const std::string kPlyHead = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n"
                             "property float y\nproperty float z\n";
const std::string kTriangle = "0 0 0\n1 0 0\n0 1 0\n";

TEST(MalformedPly, EachCheckRefusesWithItsReason)
{
    const std::string face = "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
    const std::string ok = kPlyHead + face + kTriangle;
    struct Case {
        const char *name, *says;
        std::string bytes;
    } const cases[] = {
        {"empty", "empty", ""},
        {"not-ply", "not a PLY file", "PLY\n" + ok.substr(4)},
        {"no-end-header", "no end_header", kPlyHead},
        {"bad-format", "unknown PLY format", "ply\nformat binary_middle_endian 1.0\nend_header\n"},
        {"bad-keyword", "unknown PLY header keyword", "ply\nformat ascii 1.0\nelemnt x 1\n"},
        {"property-first", "property before any element",
         "ply\nformat ascii 1.0\nproperty float x\nend_header\n"},
        {"bad-type", "unknown property type",
         "ply\nformat ascii 1.0\nelement vertex 1\nproperty half x\nend_header\n"},
        {"float-count", "count type must be an integer",
         kPlyHead + "element face 1\nproperty list float int vertex_indices\nend_header\n"},
        {"no-z", "no scalar property z",
         "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
         "end_header\n0 0\n"},
        {"twice-x", "a second property 'x'", kPlyHead + "property float x\n" + face},
        {"no-list", "no vertex_indices list",
         kPlyHead + "element face 1\nproperty int a\nend_header\n" + kTriangle + "1\n"},
        {"huge-vertex-count", "too short",
         "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\n"
         "property float x\nproperty float y\nproperty float z\nend_header\n" +
             std::string(24, '\0')},
        {"huge-list", "announces 4000000000 values",
         "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
         "property float y\nproperty float z\nelement face 1\n"
         "property list uint int vertex_indices\nend_header\n" +
             std::string(36, '\0') + std::string("\x00\x28\x6b\xee", 4) +
             std::string(12, '\0')},
        {"truncated-scalars", "too short",
         "ply\nformat binary_big_endian 1.0\nelement vertex 1\nproperty float x\n"
         "property double y\nproperty float z\nend_header\n" + std::string(10, '\0')},
        {"truncated-list", "ends inside it",
         "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\n"
         "property float y\nproperty float z\nelement face 2\n"
         "property list uchar int vertex_indices\nend_header\n" + std::string(36, '\0') +
             std::string("\x03\0\0\0\0\x01\0\0\0\x02\0\0\0", 13)},
        {"short-line", "fewer values than its properties", kPlyHead + face + "0 0 0\n1 0\n0 1 0\n3 0 1 2\n"},
        {"long-line", "values more than its properties", kPlyHead + face + kTriangle + "3 0 1 2 7\n"},
        {"list-too-long", "announces 4 values", ok + "4 0 1 2\n"},
        {"index-out", "names no vertex", ok + "3 0 1 3\n"},
        {"index-negative", "names no vertex", ok + "3 0 -1 2\n"},
        {"two-vertex-face", "lines and points are not surfaces", ok + "2 0 1\n"},
        {"nan", "not a finite float", kPlyHead + face + "0 0 0\nnan 0 0\n0 1 0\n3 0 1 2\n"},
        {"double-overflow", "not a finite float",
         "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
         "property double z\n" + face + "0 0 0\n1e300 0 0\n0 1 0\n3 0 1 2\n"},
        {"not-a-number", "is not a number", kPlyHead + face + "0 0 0\n1,5 0 0\n0 1 0\n3 0 1 2\n"},
        {"uchar-range", "out of its type's range", ok + "300 0 1 2\n"},
        {"missing-faces", "too short for them", ok},
        {"missing-face-line", "the file ends before it", kPlyHead + "element edge 1\n"
         "property uchar a\nproperty uchar b\nend_header\n" + kTriangle + "\n\n\n\n"},
        {"no-faces", "no triangles", kPlyHead + "end_header\n" + kTriangle},
    };
    for (const auto &c : cases) {
        const std::string what = refusal(std::string(c.name) + ".ply", c.bytes);
        EXPECT_NE(what.find(c.says), std::string::npos) << c.name << ": " << what;
    }
}

TEST(GoodPly, VariantsOfTheLayoutLoad)
{
    struct Case {
        const char *name;
        std::string bytes;
        std::vector<float> positions;
        std::vector<uint32_t> indices;
    } const cases[] = {
        {"crlf", "ply\r\nformat ascii 1.0\r\nelement vertex 3\r\nproperty float x\r\n"
                 "property float y\r\nproperty float z\r\nelement face 1\r\n"
                 "property list uint8 uint32 vertex_index\r\nend_header\r\n"
                 "0 0 0\r\n1 0 0\r\n0 1 0\r\n3 2 1 0\r\n",
         {0, 0, 0, 1, 0, 0, 0, 1, 0}, {2, 1, 0}},
        {"zyx-quad-int", "ply\nformat ascii 1.0\ncomment z first\nelement vertex 4\n"
                         "property int z\nproperty short y\nproperty char x\nelement face 1\n"
                         "property list uchar int vertex_indices\nend_header\n"
                         "1 2 3\n4 5 6\n7 8 -9\n0 0 0\n\n4 0 1 2 3\n",
         {3, 2, 1, 6, 5, 4, -9, 8, 7, 0, 0, 0}, {0, 1, 2, 0, 2, 3}},
    };
    for (const auto &c : cases) {
        SCOPED_TRACE(c.name);
        const std::string path = temp_path(std::string(c.name) + ".ply");
        write_file(path, c.bytes);
        const fpgray::Mesh m = fpgray::load_mesh(path);
        EXPECT_EQ(m.positions, c.positions);
        EXPECT_EQ(m.indices, c.indices);
        std::remove(path.c_str());
    }
}

TEST(MalformedOff, EachCheckRefusesWithItsReason)
{
    const std::string ok = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n";
    struct Case {
        const char *name, *says;
        std::string bytes;
    } const cases[] = {
        {"empty", "empty", "\n# nothing\n"},
        {"not-off", "not an OFF file", "PLY\n3 1 0\n"},
        {"4d", "only three-dimensional", "4OFF\n1 0 0\n0 0 0 0\n"},
        {"binary", "binary OFF", "OFF BINARY\n"},
        {"no-counts", "ends before its counts", "OFF\n"},
        {"bad-counts", "counts line must be", "OFF\n3\n"},
        {"count-not-number", "is not a number", "OFF\n3 x 0\n"},
        {"huge-counts", "too short", "OFF\n4000000000 4000000000 0\n0 0 0\n"},
        {"vertex-short", "needs three coordinates", "OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n"},
        {"vertex-nan", "not a finite float", "OFF\n3 1 0\n0 0 0\ninf 0 0\n0 1 0\n3 0 1 2\n"},
        {"vertex-junk", "is not a number", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1x 0\n3 0 1 2\n"},
        {"missing-face", "ends at face 0", ok + "\n\n\n\n\n\n\n\n"},
        {"face-of-two", "lines and points are not surfaces", ok + "2 0 1     \n"},
        {"face-short", "announces 4 vertices and lists 3", ok + "4 0 1 2   \n"},
        {"face-index", "names vertex 3", ok + "3 0 1 3     \n"},
        {"face-negative", "names vertex -1", ok + "3 0 -1 2    \n"},
        {"face-float", "is not an integer", ok + "3 0 1.0 2   \n"},
        {"no-faces", "no triangles", "OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n"},
    };
    // a comment at the end, so the size check does not answer for the others
    const std::string pad = "\n# " + std::string(60, '-') + "\n";
    for (const auto &c : cases) {
        const std::string what = refusal(std::string(c.name) + ".off", c.bytes + pad);
        EXPECT_NE(what.find(c.says), std::string::npos) << c.name << ": " << what;
    }
}

TEST(GoodOff, CountsOnTheKeywordLineAndPrefixesLoad)
{
    const std::string path = temp_path("stnoff.off");
    write_file(path, "STNOFF 4 1 0 # counts here\n0 0 0 0 0 1 0.5 0.5\n1 0 0 0 0 1 0 0\n"
                     "1 1 0 0 0 1 0 0\n0 1 0 0 0 1 0 0\n4 0 1 2 3 0.1 0.2 0.3\n");
    const fpgray::Mesh m = fpgray::load_mesh(path);
    EXPECT_EQ(m.positions, (std::vector<float>{0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0}));
    EXPECT_EQ(m.indices, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3}));
    std::remove(path.c_str());
}

}  // namespace
