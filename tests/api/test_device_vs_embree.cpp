// SPDX-License-Identifier: MIT
// The library on the device under test against Embree 3.13, on every mesh
// in shared/scenes, primary and diffuse-bounce rays.
#include <gtest/gtest.h>

#include "api_helpers.hpp"

using namespace fpgtest;

namespace {

class Meshes : public ::testing::TestWithParam<std::string> {};

TEST_P(Meshes, NearestHitsMatchEmbree)
{
    const MeshCase &c = mesh_case(GetParam());
    fpgray::Device dev(test_device_name());
    fpgray::Scene scene = dev.upload(c.mesh);
    for (int pass = 0; pass < 2; ++pass) {
        const auto &rays = pass ? c.bounce : c.primary;
        const auto &ref = pass ? c.ref_bounce : c.ref_primary;
        auto hits = dev.intersect(scene, to_api(rays));
        CompareStats st = judge(c, rays, hits, ref);
        EXPECT_TRUE(st.ok()) << GetParam() << (pass ? " bounce: " : " primary: ") << st.summary();
        EXPECT_GT(st.hits, rays.size() / 20) << st.summary();
        size_t bary = 0;
        for (size_t i = 0; i < rays.size(); ++i) {
            EXPECT_EQ(hits[i].error, 0u);
            if (hits[i].hit() && ref[i].hit && hits[i].prim_id == ref[i].prim) {
                EXPECT_NEAR(hits[i].u, ref[i].u, 1e-3) << i;
                EXPECT_NEAR(hits[i].v, ref[i].v, 1e-3) << i;
                ++bary;
            }
            if (!hits[i].hit()) {
                EXPECT_EQ(hits[i].t, rays[i].tmax);
            }
        }
        EXPECT_GT(bary, 0u);
        std::printf("[ %s %s ] %s\n", GetParam().c_str(), pass ? "bounce" : "primary",
                    st.summary().c_str());
    }
}

TEST_P(Meshes, OcclusionMatchesEmbree)
{
    const MeshCase &c = mesh_case(GetParam());
    fpgray::Device dev(test_device_name());
    fpgray::Scene scene = dev.upload(c.mesh);
    // shadow rays: half stop before the nearest hit, half beyond it
    std::vector<TestRay> rays = c.bounce;
    for (size_t i = 0; i < rays.size(); ++i)
        rays[i].tmax = c.ref_bounce[i].hit ? float(c.ref_bounce[i].t * (i % 2 ? 0.5 : 2.0)) : 10.f;
    auto occ = dev.occluded(scene, to_api(rays));
    auto ref = c.embree->occluded_all(rays);
    size_t wrong = 0, guarded = 0, blocked = 0;
    for (size_t i = 0; i < rays.size(); ++i) {
        blocked += ref[i];
        if (bool(occ[i]) == ref[i])
            continue;
        if (c.ref_bounce[i].hit &&
            within_pbrt_guard(c.mesh, rays[i], c.ref_bounce[i].prim, c.ref_bounce[i].t))
            ++guarded;
        else
            ++wrong;
    }
    EXPECT_EQ(wrong, 0u);
    EXPECT_LE(guarded * 100, rays.size());
    EXPECT_GT(blocked, 0u);
}

INSTANTIATE_TEST_SUITE_P(AllMeshes, Meshes, ::testing::ValuesIn(all_scene_names()),
                         [](const auto &p) { return scene_param_name(p.param); });

}  // namespace
