// SPDX-License-Identifier: MIT
// libFuzzer target: the mesh loaders (OBJ through tinyobjloader, PLY and
// OFF through assimp, RTMESH1 .bin our own) on arbitrary bytes. The first
// byte picks the format; the rest is the file.
//
// PLY and OFF are left out unless FPGRAY_FUZZ_ASSIMP=1: Debian's assimp
// (5.2.5) dies with SIGSEGV on a malformed OFF file, leaks on a malformed
// PLY file and loops on another, each within seconds (reproducers in
// tests/fuzz/findings/, docs/reliability.md). They stay out until
// load_mesh() no longer hands these files to assimp.
//   - a file either loads or is refused with fpgray::Error (MeshFormat),
//     nothing else escapes;
//   - a loaded mesh is well formed: whole triangles, at least one, every
//     index names a vertex, three coordinates per vertex.
#include <unistd.h>

#include <cstdio>
#include <string>

#include "fpgray/error.hpp"
#include "fpgray/mesh.hpp"
#include "fuzz_input.hpp"

using fuzz::Input;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const ext[] = {"obj", "ply", "off", "bin"};
    static std::string dir;

    if (size < 1)
        return 0;
    if (dir.empty()) {
        const char *t = getenv("TMPDIR");
        dir = t && *t ? t : "/tmp";
    }
    static const bool with_assimp = getenv("FPGRAY_FUZZ_ASSIMP") &&
                                    std::string(getenv("FPGRAY_FUZZ_ASSIMP")) == "1";
    unsigned fmt = data[0] % 4;
    if ((fmt == 1 || fmt == 2) && !with_assimp)
        fmt = fmt == 1 ? 0 : 3;  // OBJ or RTMESH1 instead
    const std::string path = dir + "/fpgray-fuzz-mesh-" + std::to_string(getpid()) +
                             "." + ext[fmt];
    FILE *f = std::fopen(path.c_str(), "wb");
    FUZZ_CHECK(f);
    FUZZ_CHECK(std::fwrite(data + 1, 1, size - 1, f) == size - 1);
    std::fclose(f);
    try {
        fpgray::Mesh m = fpgray::load_mesh(path);
        FUZZ_CHECK(m.positions.size() % 3 == 0);
        FUZZ_CHECK(m.indices.size() % 3 == 0 && !m.indices.empty());
        for (uint32_t i : m.indices)
            FUZZ_CHECK(i < m.vertex_count());
    } catch (const fpgray::Error &e) {
        FUZZ_CHECK(e.code() == fpgray::ErrorCode::MeshFormat);
    }
    std::remove(path.c_str());
    return 0;
}
