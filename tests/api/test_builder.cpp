// SPDX-License-Identifier: MIT
// The scene compiler: pbrt-v3's SAH k-d tree rules, checked by walking the
// tree it produced.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <set>

#include "fpgray/fpgray.hpp"
#include "fpgray/hw.h"
#include "fpgray/error.hpp"
#include "fpgray/scene.hpp"
#include "scenes.hpp"

using namespace fpgray;

namespace {

struct Walk {
    std::set<uint32_t> prims;
    size_t nodes = 0, leaves = 0, refs = 0;
    int depth = 0;
    bool children_ok = true;
};

Walk walk(const CompiledScene &cs)
{
    Walk w;
    const auto &nodes = cs.nodes();
    std::function<void(uint32_t, int)> visit = [&](uint32_t i, int depth) {
        if (i >= nodes.size()) {
            w.children_ok = false;
            return;
        }
        w.nodes++;
        w.depth = std::max(w.depth, depth);
        const fpgray::KdNode &n = nodes[i];
        if (n.flags == fpgray::kLeafNode) {
            w.leaves++;
            w.refs += n.nprims;
            if (n.nprims == 1)
                w.prims.insert(n.one_primitive);
            for (uint32_t k = 0; n.nprims > 1 && k < n.nprims; ++k)
                w.prims.insert(cs.prim_indices().at(n.primidx_offset + k));
            return;
        }
        if (n.above_child <= i + 1)
            w.children_ok = false;
        visit(i + 1, depth + 1);
        visit(n.above_child, depth + 1);
    };
    visit(0, 0);
    return w;
}

TEST(Builder, PbrtDefaultsAndDepthRule)
{
    BuildOptions o;
    EXPECT_EQ(o.isect_cost, 80);
    EXPECT_EQ(o.traversal_cost, 1);
    EXPECT_EQ(o.empty_bonus, 0.5f);
    EXPECT_EQ(o.max_prims, 1);
    EXPECT_LE(o.max_depth, 0);
    for (const auto &name : fpgtest::all_scene_names()) {
        Mesh m = load_mesh(fpgtest::scene_path(name));
        CompiledScene cs = compile_scene(m);
        const size_t n = m.triangle_count();
        const int log2n = 63 - __builtin_clzll(n);
        EXPECT_EQ(cs.stats().max_depth_allowed, int(std::lround(8 + 1.3 * log2n))) << name;
        Walk w = walk(cs);
        EXPECT_TRUE(w.children_ok) << name;
        EXPECT_EQ(w.nodes, cs.nodes().size()) << name << ": every node reachable, once";
        EXPECT_EQ(w.nodes, cs.stats().nodes);
        EXPECT_EQ(w.leaves, cs.stats().leaves);
        EXPECT_EQ(w.refs, cs.stats().prim_references);
        EXPECT_EQ(w.depth, cs.stats().depth);
        EXPECT_LE(w.depth, cs.stats().max_depth_allowed);
        // every triangle reachable from the root
        EXPECT_EQ(w.prims.size(), n) << name;
        // pbrt: leaves hold more than maxPrims only when refining stopped
        // early; most leaves are small
        EXPECT_LT(double(w.refs) / double(w.leaves), 8.0) << name;
        EXPECT_GT(cs.stats().empty_leaves, 0u) << name;
    }
}

TEST(Builder, DeterministicAndSensitiveToOptions)
{
    Mesh m = load_mesh(fpgtest::scene_path("teapot.obj"));
    CompiledScene a = compile_scene(m), b = compile_scene(m);
    ASSERT_EQ(a.nodes().size(), b.nodes().size());
    EXPECT_EQ(std::memcmp(a.nodes().data(), b.nodes().data(), a.nodes().size() * 16), 0);
    EXPECT_EQ(a.prim_indices(), b.prim_indices());
    BuildOptions four;
    four.max_prims = 4;
    CompiledScene c = compile_scene(m, four);
    EXPECT_LT(c.nodes().size(), a.nodes().size());
    BuildOptions shallow;
    shallow.max_depth = 3;
    CompiledScene d = compile_scene(m, shallow);
    EXPECT_LE(d.stats().depth, 3);
    EXPECT_EQ(walk(d).prims.size(), m.triangle_count());
}

TEST(Builder, SahSeparatesDistantTriangles)
{
    // two small triangles far apart on x: the root splits between them
    Mesh m;
    m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 100, 0, 0, 101, 0, 0, 100, 1, 0};
    m.indices = {0, 1, 2, 3, 4, 5};
    CompiledScene cs = compile_scene(m);
    const fpgray::KdNode &root = cs.nodes()[0];
    ASSERT_NE(root.flags, fpgray::kLeafNode);
    EXPECT_EQ(root.flags, 0u);
    EXPECT_GE(root.split, 1.0f);
    EXPECT_LE(root.split, 100.0f);
}

TEST(Builder, DepthIsCappedAtTheCardsStack)
{
    Mesh m = load_mesh(fpgtest::scene_path("cornell_box.obj"));
    BuildOptions deep;
    deep.max_depth = 86;
    EXPECT_THROW(compile_scene(m, deep), Error);
    deep.max_depth = 85;
    EXPECT_NO_THROW(compile_scene(m, deep));
}

TEST(Builder, BrokenMeshesAreRefusedWithTheReason)
{
    Mesh empty;
    try {
        compile_scene(empty);
        FAIL();
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), ErrorCode::BadScene);
    }
    Mesh nan;
    nan.positions = {0, 0, 0, 1, 0, 0, 0, NAN, 0, 0, 0, 1, 1, 0, 1, 0, 1, 1};
    nan.indices = {3, 4, 5, 0, 1, 2};
    try {
        compile_scene(nan);
        FAIL();
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), ErrorCode::BadScene);
        EXPECT_NE(std::string(e.what()).find("triangle 1"), std::string::npos) << e.what();
    }
    Mesh inf = nan;
    inf.positions[7] = INFINITY;
    EXPECT_THROW(compile_scene(inf), Error);
    Mesh bad_index;
    bad_index.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    bad_index.indices = {0, 1, 7};
    EXPECT_THROW(compile_scene(bad_index), Error);
}

TEST(Builder, AVertexTheCardsBoundsCannotHoldIsRefusedAtCompileTime)
{
    // finite, but past the card's CHGSCN limit (hw.h FPG_COORD_LIMIT, the
    // data sheet's 6.5): compiled, the card refused the scene with a bare
    // BAD_SCENE at upload (found by fuzz_scene_compiler; its corpus keeps
    // the input)
    const float huge = std::nextafter(std::numeric_limits<float>::max(), 0.0f);
    ASSERT_FALSE(huge < FPG_COORD_LIMIT);
    for (int axis = 0; axis < 3; ++axis)
        for (float v : {huge, -huge}) {
            Mesh m;
            m.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 0, 1, 1};
            m.indices = {0, 1, 2, 3, 4, 5};
            m.positions[9 + size_t(axis)] = v;
            try {
                compile_scene(m);
                ADD_FAILURE() << "axis " << axis << " value " << v << " compiled";
            } catch (const Error &e) {
                EXPECT_EQ(e.code(), ErrorCode::BadScene);
                EXPECT_NE(std::string(e.what()).find("triangle 1"), std::string::npos)
                    << e.what();
            }
        }
    // just inside the limit, the scene compiles and the card takes it
    Mesh inside;
    inside.positions = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 0, 1, 1};
    inside.indices = {0, 1, 2, 3, 4, 5};
    inside.positions[9] = std::nextafter(FPG_COORD_LIMIT, 0.0f);
    fpgray::Device dev("emu");
    EXPECT_NO_THROW(dev.upload(compile_scene(inside)));
}

}  // namespace
