// SPDX-License-Identifier: MIT
#include "tracers.hpp"

#include <embree3/rtcore.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <thread>

namespace fpgex {
namespace {

class FpgrayTracer : public Tracer {
public:
    FpgrayTracer(const fpgray::Mesh &mesh, const std::string &device)
        : dev_(device), scene_(dev_.upload(mesh))
    {
    }
    std::string name() const override { return "fpgray (" + dev_.info().name + ")"; }
    void intersect(const std::vector<fpgray::Ray> &rays, std::vector<fpgray::Hit> &hits) override
    {
        hits.resize(rays.size());
        dev_.intersect(scene_, rays.data(), hits.data(), rays.size());
    }
    void occluded(const std::vector<fpgray::Ray> &rays, std::vector<uint8_t> &out) override
    {
        out.resize(rays.size());
        dev_.occluded(scene_, rays.data(), out.data(), rays.size());
    }

private:
    fpgray::Device dev_;
    fpgray::Scene scene_;
};

void embree_error(void *, RTCError code, const char *str)
{
    std::fprintf(stderr, "embree error %d: %s\n", int(code), str ? str : "");
    std::abort();
}

class EmbreeTracer : public Tracer {
public:
    EmbreeTracer(const fpgray::Mesh &mesh, unsigned threads) : threads_(std::max(1u, threads))
    {
        dev_ = rtcNewDevice(nullptr);
        if (!dev_)
            throw std::runtime_error("embree: rtcNewDevice failed");
        rtcSetDeviceErrorFunction(dev_, embree_error, nullptr);
        scene_ = rtcNewScene(dev_);
        rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
        RTCGeometry g = rtcNewGeometry(dev_, RTC_GEOMETRY_TYPE_TRIANGLE);
        auto *v = static_cast<float *>(rtcSetNewGeometryBuffer(
            g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 12, mesh.vertex_count()));
        std::memcpy(v, mesh.positions.data(), mesh.positions.size() * 4);
        auto *ix = static_cast<unsigned *>(rtcSetNewGeometryBuffer(
            g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 12, mesh.triangle_count()));
        std::memcpy(ix, mesh.indices.data(), mesh.indices.size() * 4);
        rtcCommitGeometry(g);
        rtcAttachGeometry(scene_, g);
        rtcReleaseGeometry(g);
        rtcCommitScene(scene_);
    }
    ~EmbreeTracer() override
    {
        rtcReleaseScene(scene_);
        rtcReleaseDevice(dev_);
    }
    std::string name() const override { return "embree"; }

    void intersect(const std::vector<fpgray::Ray> &rays, std::vector<fpgray::Hit> &hits) override
    {
        hits.resize(rays.size());
        parallel(rays.size(), [&](size_t i) {
            RTCIntersectContext ctx;
            rtcInitIntersectContext(&ctx);
            RTCRayHit rh;
            fill(rh.ray, rays[i]);
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(scene_, &ctx, &rh);
            fpgray::Hit &h = hits[i];
            h = fpgray::Hit();
            h.t = rays[i].tmax;
            if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) {
                h.t = rh.ray.tfar;
                h.prim_id = rh.hit.primID;
                h.u = rh.hit.u;
                h.v = rh.hit.v;
            }
        });
    }
    void occluded(const std::vector<fpgray::Ray> &rays, std::vector<uint8_t> &out) override
    {
        out.resize(rays.size());
        parallel(rays.size(), [&](size_t i) {
            RTCIntersectContext ctx;
            rtcInitIntersectContext(&ctx);
            RTCRay r;
            fill(r, rays[i]);
            rtcOccluded1(scene_, &ctx, &r);
            out[i] = r.tfar == -std::numeric_limits<float>::infinity();
        });
    }

private:
    static void fill(RTCRay &r, const fpgray::Ray &x)
    {
        r.org_x = x.org[0], r.org_y = x.org[1], r.org_z = x.org[2];
        r.dir_x = x.dir[0], r.dir_y = x.dir[1], r.dir_z = x.dir[2];
        r.tnear = 0;
        r.tfar = x.tmax;
        r.mask = 0xffffffffu;
        r.flags = 0;
        r.time = 0;
    }
    template <typename Fn>
    void parallel(size_t n, Fn fn)
    {
        if (threads_ == 1 || n < 1024) {
            for (size_t i = 0; i < n; ++i)
                fn(i);
            return;
        }
        std::vector<std::thread> pool;
        for (unsigned w = 0; w < threads_; ++w)
            pool.emplace_back([&, w] {
                for (size_t i = w; i < n; i += threads_)
                    fn(i);
            });
        for (auto &t : pool)
            t.join();
    }

    unsigned threads_;
    RTCDevice dev_;
    RTCScene scene_;
};

}  // namespace

std::unique_ptr<Tracer> make_fpgray_tracer(const fpgray::Mesh &mesh, const std::string &device)
{
    return std::make_unique<FpgrayTracer>(mesh, device);
}

std::unique_ptr<Tracer> make_embree_tracer(const fpgray::Mesh &mesh, unsigned threads)
{
    return std::make_unique<EmbreeTracer>(mesh, threads);
}

}  // namespace fpgex
