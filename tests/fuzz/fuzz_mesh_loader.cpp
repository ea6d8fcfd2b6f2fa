// SPDX-License-Identifier: MIT
// libFuzzer target: the mesh loaders (OBJ through tinyobjloader; PLY, OFF
// and RTMESH1 .bin the library's own) on arbitrary bytes. The first byte
// picks the format; the rest is the file. corpus/mesh_loader/assimp-* are
// the files that crashed, leaked and hung assimp 5.2.5, which read PLY and
// OFF before the library had its own readers (docs/reliability.md).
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
    const unsigned fmt = data[0] % 4;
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
