// SPDX-License-Identifier: MIT
// Shared pieces of the library's tests: the device under test, rays in both
// forms, cached meshes with their Embree references.
#ifndef FPGRAY_TEST_API_HELPERS_HPP
#define FPGRAY_TEST_API_HELPERS_HPP

#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "compare.hpp"
#include "embree_oracle.hpp"
#include "fpgray/fpgray.hpp"
#include "rays.hpp"
#include "scenes.hpp"

namespace fpgtest {

// The device every library test runs on: $FPGRAY_TEST_DEVICE (e.g.
// /dev/fpgray0 in the guest), else the in-process card. One suite, two
// backends.
inline std::string test_device_name()
{
    const char *d = std::getenv("FPGRAY_TEST_DEVICE");
    return (d && *d) ? d : "emu";
}

inline std::vector<fpgray::Ray> to_api(const std::vector<TestRay> &rays)
{
    std::vector<fpgray::Ray> out(rays.size());
    for (size_t i = 0; i < rays.size(); ++i) {
        for (int k = 0; k < 3; ++k) {
            out[i].org[k] = rays[i].o[k];
            out[i].dir[k] = rays[i].d[k];
        }
        out[i].tmax = rays[i].tmax;
    }
    return out;
}

// Two triangles covering [-1, 1]^2 at height z, facing the rays of ray_z().
inline fpgray::Mesh quad_at(float z)
{
    fpgray::Mesh m;
    m.positions = {-1, -1, z, 1, -1, z, 1, 1, z, -1, 1, z};
    m.indices = {0, 1, 2, 0, 2, 3};
    return m;
}

// A ray from (x, y, 0) along +z.
inline fpgray::Ray ray_z(float x, float y, float tmax = INFINITY)
{
    return fpgray::Ray{{x, y, 0}, {0, 0, 1}, tmax};
}

inline Observed observed(const fpgray::Hit &h) { return Observed{h.hit(), h.t, h.prim_id}; }

struct MeshCase {
    std::string name;
    fpgray::Mesh mesh;
    std::unique_ptr<EmbreeScene> embree;
    std::vector<TestRay> primary, bounce;
    std::vector<RefHit> ref_primary, ref_bounce;
};

inline const MeshCase &mesh_case(const std::string &name, int res = 96)
{
    static std::map<std::string, std::unique_ptr<MeshCase>> cache;
    const std::string key = name + "/" + std::to_string(res);
    auto it = cache.find(key);
    if (it != cache.end())
        return *it->second;
    auto c = std::make_unique<MeshCase>();
    c->name = name;
    c->mesh = fpgray::load_mesh(scene_path(name));
    c->embree = std::make_unique<EmbreeScene>(c->mesh);
    c->primary = camera_rays(scene_camera(name, c->mesh), res, res);
    c->ref_primary = c->embree->intersect_all(c->primary);
    c->bounce = bounce_rays(c->mesh, c->primary, c->ref_primary, 11);
    c->ref_bounce = c->embree->intersect_all(c->bounce);
    return *cache.emplace(key, std::move(c)).first->second;
}

inline CompareStats judge(const MeshCase &c, const std::vector<TestRay> &rays,
                          const std::vector<fpgray::Hit> &hits, const std::vector<RefHit> &ref)
{
    CompareStats st;
    for (size_t i = 0; i < rays.size(); ++i)
        compare_one(c.mesh, rays[i], observed(hits[i]), ref[i], st, i);
    return st;
}

}  // namespace fpgtest

#endif
