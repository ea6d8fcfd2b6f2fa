// SPDX-License-Identifier: MIT
// The fast SAH builder (api/src/kdtree_sah_builder.cpp) against the builder
// before issue 12 (reference_kdtree_builder.cpp, built here side by side):
// the same nodes byte for byte and the same primitive indices in the same
// order, on one thread and on several, for every mesh in shared/scenes and
// for random and degenerate inputs (flat, coincident, lattice triangles with
// huge numbers of equal edges, -0.0 beside +0.0), and under other build
// options. Equal edges are where a builder may most easily go its own way:
// pbrt sorts them with std::sort, which leaves them in no documented order,
// and that order is the order of the primitives in a leaf.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "fpgray/error.hpp"
#include "fpgray/scene.hpp"
#include "pbrt_scene.hpp"
#include "reference_kdtree_builder.hpp"
#include "rng.hpp"
#include "scenes.hpp"

using namespace fpgray;

namespace {

// compile_scene on this many threads ($FPGRAY_BUILD_THREADS, read per call)
CompiledScene compile_on(const Mesh &mesh, int threads, const BuildOptions &opt)
{
    setenv("FPGRAY_BUILD_THREADS", std::to_string(threads).c_str(), 1);
    CompiledScene cs = compile_scene(mesh, opt);
    unsetenv("FPGRAY_BUILD_THREADS");
    return cs;
}

// Everything of the tree that reaches card RAM, compared with the reference;
// the first difference named. Returns the reference's multi-primitive leaf
// references, so a caller can check that leaf order was compared at all.
size_t expect_same_tree(const Mesh &mesh, const BuildOptions &opt, const std::string &what)
{
    const fpgtest::ReferenceTree ref = fpgtest::reference_kdtree(mesh, opt);
    for (int threads : {1, 2, 3}) {
        const CompiledScene cs = compile_on(mesh, threads, opt);
        const std::string where = what + ", " + std::to_string(threads) + " thread(s)";
        EXPECT_EQ(cs.stats().max_depth_allowed, ref.max_depth) << where;
        EXPECT_EQ(cs.stats().depth, ref.depth) << where;
        for (int k = 0; k < 3; ++k) {
            EXPECT_EQ(std::memcmp(&cs.bounds_min()[k], &ref.world_min[k], 4), 0) << where;
            EXPECT_EQ(std::memcmp(&cs.bounds_max()[k], &ref.world_max[k], 4), 0) << where;
        }
        EXPECT_EQ(cs.nodes().size(), ref.nodes.size()) << where;
        const size_t nn = std::min(cs.nodes().size(), ref.nodes.size());
        for (size_t i = 0; i < nn; ++i) {
            if (std::memcmp(&cs.nodes()[i], &ref.nodes[i], sizeof(fpg_node)) != 0) {
                const fpgray::KdNode &a = cs.nodes()[i];
                const fpg_node &b = ref.nodes[i];
                ADD_FAILURE() << where << ": node " << i << " of " << nn << " differs: flags "
                              << a.flags << " vs " << b.flags << ", word0 " << a.word0 << " vs "
                              << b.word0 << ", word2 " << a.word2 << " vs " << b.word2;
                break;
            }
        }
        EXPECT_EQ(cs.prim_indices().size(), ref.prim_indices.size()) << where;
        const size_t np = std::min(cs.prim_indices().size(), ref.prim_indices.size());
        for (size_t i = 0; i < np; ++i) {
            if (cs.prim_indices()[i] != ref.prim_indices[i]) {
                ADD_FAILURE() << where << ": primitive index " << i << " of " << np << " is "
                              << cs.prim_indices()[i] << ", the old builder's "
                              << ref.prim_indices[i];
                break;
            }
        }
    }
    return ref.prim_indices.size();
}

void add_triangle(Mesh &m, const float a[3], const float b[3], const float c[3])
{
    const uint32_t base = uint32_t(m.vertex_count());
    for (const float *p : {a, b, c})
        m.positions.insert(m.positions.end(), p, p + 3);
    for (uint32_t k = 0; k < 3; ++k)
        m.indices.push_back(base + k);
}

Mesh random_triangles(size_t n, uint64_t seed, float size)
{
    fpgtest::Rng rng(seed);
    Mesh m;
    for (size_t t = 0; t < n; ++t) {
        float c[3], v[3][3];
        for (float &x : c)
            x = rng.uniform() * 10 - 5;
        for (auto &p : v)
            for (int k = 0; k < 3; ++k)
                p[k] = c[k] + (rng.uniform() - 0.5f) * size;
        add_triangle(m, v[0], v[1], v[2]);
    }
    return m;
}

// Vertices on a coarse integer lattice: nearly every edge equals many others.
// With signed_zero, a coordinate 0 is written as -0.0f half of the time.
Mesh lattice_triangles(size_t n, uint64_t seed, uint32_t cells, bool signed_zero)
{
    fpgtest::Rng rng(seed);
    Mesh m;
    for (size_t t = 0; t < n; ++t) {
        float v[3][3];
        for (auto &p : v)
            for (float &x : p) {
                x = float(int(rng.below(cells)) - int(cells / 2));
                if (signed_zero && x == 0 && rng.below(2))
                    x = -0.0f;
            }
        add_triangle(m, v[0], v[1], v[2]);
    }
    return m;
}

}  // namespace

class BuilderIdentityScene : public ::testing::TestWithParam<std::string> {};

TEST_P(BuilderIdentityScene, SameTreeAsTheOldBuilder)
{
    const std::string name = GetParam();
    Mesh mesh = name.find(".pbrt") != std::string::npos
                    ? fpgex::load_pbrt_scene(fpgtest::scene_path(name)).mesh
                    : load_mesh(fpgtest::scene_path(name));
    EXPECT_GT(expect_same_tree(mesh, BuildOptions(), name), 0u) << "no leaf order compared";
}

static std::vector<std::string> identity_scenes()
{
    std::vector<std::string> v = fpgtest::all_scene_names();
    v.push_back("pbrt-v3/bathroom/bathroom.pbrt");
    v.push_back("pbrt-v3/coffee-splash/splash.pbrt");
    return v;
}

INSTANTIATE_TEST_SUITE_P(EveryMesh, BuilderIdentityScene, ::testing::ValuesIn(identity_scenes()),
                         [](const auto &p) {
                             return fpgtest::scene_param_name(
                                 p.param.substr(p.param.rfind('/') + 1));
                         });

TEST(BuilderIdentity, RandomTriangles)
{
    for (uint64_t seed : {1, 2, 3})
        for (size_t n : {1, 2, 3, 17, 300, 5000})
            expect_same_tree(random_triangles(n, seed, 0.7f), BuildOptions(),
                             "random " + std::to_string(n) + " seed " + std::to_string(seed));
    // enough for subtrees on other threads (2048 primitives and more)
    expect_same_tree(random_triangles(30000, 4, 0.7f), BuildOptions(), "random 30000");
    // long thin triangles straddle many splits
    expect_same_tree(random_triangles(8000, 9, 6.0f), BuildOptions(), "random large");
}

TEST(BuilderIdentity, LatticeTrianglesWithHugeCountsOfEqualEdges)
{
    size_t leaf_refs = 0;
    for (uint32_t cells : {2u, 3u, 8u, 40u})
        for (size_t n : {50, 3000, 30000})
            leaf_refs += expect_same_tree(lattice_triangles(n, cells * 7 + n, cells, false),
                                          BuildOptions(),
                                          "lattice " + std::to_string(cells) + "^3, " +
                                              std::to_string(n) + " triangles");
    EXPECT_GT(leaf_refs, 0u);
}

// A row of n equal triangles, one per unit along x: the SAH costs of the
// planes either side of the gap in the middle are equal (equal counts, and
// p_below + p_above exact), and the middle is where a large node's sweep is
// cut in two parts for two threads. pbrt keeps the first of equal costs;
// so must the parts' minima when combined.
Mesh triangle_row(size_t n)
{
    Mesh m;
    for (size_t i = 0; i < n; ++i) {
        const float x = float(i);
        const float a[3] = {x, 0, 0}, b[3] = {x + 0.5f, 1, 0}, c[3] = {x, 1, 1};
        add_triangle(m, a, b, c);
    }
    return m;
}

TEST(BuilderIdentity, EqualCostsInDifferentPartsOfTheSweep)
{
    for (size_t n : {8192, 16384, 20000})
        expect_same_tree(triangle_row(n), BuildOptions(), "row of " + std::to_string(n));
}

TEST(BuilderIdentity, NegativeZeroBesidePositiveZero)
{
    // -0 and +0 are equal edges; the split plane keeps the sign of the edge
    // the sort put there
    for (size_t n : {40, 4000, 20000})
        expect_same_tree(lattice_triangles(n, n, 3, true), BuildOptions(),
                         "signed zeros, " + std::to_string(n));
}

TEST(BuilderIdentity, FlatAndCoincidentTriangles)
{
    // every triangle in the plane z = 0
    Mesh flat = random_triangles(8000, 4, 0.5f);
    for (size_t i = 2; i < flat.positions.size(); i += 3)
        flat.positions[i] = 0;
    expect_same_tree(flat, BuildOptions(), "flat");

    // the same triangle many times, and triangles with one bounding box
    Mesh same;
    const float a[3] = {0, 0, 0}, b[3] = {1, 0, 1}, c[3] = {0, 1, 1}, d[3] = {1, 1, 0};
    for (int i = 0; i < 3000; ++i)
        add_triangle(same, a, i % 2 ? b : d, c);
    EXPECT_GT(expect_same_tree(same, BuildOptions(), "coincident"), 0u);

    // points and line segments (zero area, zero extent on some axes)
    Mesh degenerate = lattice_triangles(8000, 5, 6, false);
    for (size_t t = 0; t < degenerate.triangle_count(); ++t) {
        float *p = &degenerate.positions[9 * t];
        std::memcpy(p + 3, p, 12);                // a segment: v1 = v0
        if (t % 3 == 0)
            std::memcpy(p + 6, p, 12);            // a point
    }
    expect_same_tree(degenerate, BuildOptions(), "points and segments");

    // a regular grid of squares: coplanar, shared edges everywhere
    Mesh grid;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const float p00[3] = {float(x), float(y), 0}, p10[3] = {float(x + 1), float(y), 0},
                        p01[3] = {float(x), float(y + 1), 0},
                        p11[3] = {float(x + 1), float(y + 1), 0};
            add_triangle(grid, p00, p10, p11);
            add_triangle(grid, p00, p11, p01);
        }
    expect_same_tree(grid, BuildOptions(), "grid");
}

TEST(BuilderIdentity, OtherBuildOptions)
{
    const Mesh teapot = load_mesh(fpgtest::scene_path("teapot.obj"));
    const Mesh lattice = lattice_triangles(6000, 11, 8, true);
    BuildOptions four;
    four.max_prims = 4;
    BuildOptions shallow;
    shallow.max_depth = 6;
    BuildOptions no_bonus;
    no_bonus.empty_bonus = 0;
    BuildOptions full_bonus;
    full_bonus.empty_bonus = 1;  // every split with an empty side costs traversal only
    BuildOptions free_isect;
    free_isect.isect_cost = 0;   // every split costs the same: the first one wins
    BuildOptions free_traversal;
    free_traversal.traversal_cost = 0;
    int i = 0;
    for (const BuildOptions &o : {four, shallow, no_bonus, full_bonus, free_isect, free_traversal}) {
        expect_same_tree(teapot, o, "teapot, options " + std::to_string(i));
        expect_same_tree(lattice, o, "lattice, options " + std::to_string(i));
        ++i;
    }
}

TEST(BuilderIdentity, BadThreadCountIsRefused)
{
    const Mesh m = random_triangles(10, 1, 0.5f);
    for (const char *bad : {"0", "-1", "two", "2x", "100000"}) {
        setenv("FPGRAY_BUILD_THREADS", bad, 1);
        try {
            compile_scene(m);
            ADD_FAILURE() << "FPGRAY_BUILD_THREADS=" << bad << " accepted";
        } catch (const Error &e) {
            EXPECT_EQ(e.code(), ErrorCode::InvalidArgument) << bad;
            EXPECT_NE(std::string(e.what()).find("FPGRAY_BUILD_THREADS"), std::string::npos);
        }
    }
    unsetenv("FPGRAY_BUILD_THREADS");
}
