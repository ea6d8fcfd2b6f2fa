// SPDX-License-Identifier: MIT
// libfpgray's modern API: open a card, upload scenes, intersect any number
// of rays. For the thesis' API (class FPGRay) see FPGRay.h.
//
//   fpgray::Device dev;                                  // FPGRAY_DEVICE, a card, or "emu"
//   fpgray::Scene scene = dev.upload(fpgray::load_mesh("bunny.obj"));
//   std::vector<fpgray::Ray> rays = ...;
//   std::vector<fpgray::Hit> hits = dev.intersect(scene, rays);
//   if (hits[0].hit()) use(hits[0].t, hits[0].prim_id, hits[0].u, hits[0].v);
//
// Thread safety: a Device may be used from several threads; its transfers
// are serialized in call order (one card does one transfer at a time), and
// register reads never wait for a transfer on the in-process card.
#ifndef FPGRAY_HPP
#define FPGRAY_HPP

#include <cstddef>
#include <cstdint>
#include <functional>
#include <future>
#include <memory>
#include <string>
#include <vector>

#include "fpgray/error.hpp"
#include "fpgray/hw.h"
#include "fpgray/mesh.hpp"
#include "fpgray/scene.hpp"

namespace fpgray {

constexpr uint32_t kInvalidId = 0xffffffffu;

// A ray: origin, direction (any length), extent (0, tmax].
struct Ray {
    float org[3];
    float dir[3];
    float tmax;
};

// Ray outcome per ray error code (FPG_RAYERR_*): 0 = none.
struct Hit {
    float t = 0;                  // hit distance; the ray's tmax on a miss
    uint32_t prim_id = kInvalidId;  // caller's triangle index, kInvalidId on a miss
    float u = 0, v = 0;           // hit = (1-u-v) p0 + u p1 + v p2
    uint32_t error = 0;           // FPG_RAYERR_* if the card could not process the ray
    bool hit() const { return prim_id != kInvalidId; }
};

// The transfer primitive under every backend, the driver's contract:
// command block {command, arg}, then units * read_pattern blocks from src,
// units * write_pattern blocks to dst, scheduled per schedule.h.
struct Transfer {
    uint32_t command = 0;
    uint32_t arg = 0;
    uint8_t read_pattern = 0;
    uint8_t write_pattern = 0;
    uint16_t offset = 1;
    const void *src = nullptr;
    void *dst = nullptr;
};

struct DeviceInfo {
    std::string name;        // "emu" or the device path
    std::string backend;     // "in-process card model" or "kernel driver"
    uint32_t hw_version = 0;
    uint32_t functions = 0;  // FPG_FN_*
    uint32_t ram_lines = 0;
    uint32_t outbuf_blocks = 0;
    uint32_t resets = 0;
};

// The card's clock (docs/timing.md): what a timed card's registers say
// (FPG_REG_TM_*). An untimed card gives timed = false and zeros; a timed
// design without statistics ("1I", not "1Is") gives the cycle counts only.
struct FetcherStats {
    int kind = 0;            // 0 node fetcher (chain), 1 node fetcher (intersection
                             // path), 2 primitive indices, 3 primitives
    int instance = 0;
    double hit_rate_pct = 0; // over its last 2048 requests
};

struct CardStats {
    bool timed = false;
    bool statistics = false;           // an "s" design
    int traversal_instances = 0, intersection_instances = 0;
    uint64_t cycles = 0;               // card cycles (100 MHz) since reset
    uint32_t last_transfer_cycles = 0; // the last ray transfer, PCIe side included
    uint32_t last_kdintersect_cycles = 0;  // its first ray in to last ray out
    double raw_latency = 0;            // mean over the last 2048 rays, cycles
    double output_latency = 0;         // the same up to the in-order output
    double cache_latency = 0, ram_latency = 0;  // mean fetch latencies, cycles
    double hit_rate_pct = 0;           // mean of the fetchers' hit rates
    uint32_t max_in_flight = 0;
    uint32_t newray_stalls = 0, stack_stalls = 0, fetch_stalls = 0;
    std::vector<FetcherStats> fetchers;
};

// Operation counts of one ray of the last transfer (thesis 5.3.4).
struct RayOperations {
    uint32_t t = 0, i = 0, nf = 0, nfp = 0, pf = 0, l = 0, c = 0;
    uint32_t latency = 0;  // cycles through kdintersect
};

class Backend;
class Device;

// A scene living in one of the card's 16 slots. Copies share the slot; the
// slot and its RAM are released when the last copy (and the last transfer
// using it) is gone.
class Scene {
public:
    Scene() = default;
    bool valid() const { return bool(state_); }
    uint32_t slot() const;
    const BuildStats &stats() const;
    size_t triangle_count() const;
    uint32_t first_line() const;  // where its image starts in card RAM
    size_t ram_lines() const;

    struct State;  // implementation detail
private:
    friend class Device;
    std::shared_ptr<State> state_;
};

class Device {
public:
    // name: "emu" (in-process card; "emu:threads=N,functions=0xF,ram_mib=M,
    // outbuf=B" to configure it), a device path such as /dev/fpgray0, or ""
    // for the default: $FPGRAY_DEVICE if set, else /dev/fpgray0 if it exists,
    // else "emu". Throws Error(NoDevice) with the reason.
    explicit Device(const std::string &name = "");
    ~Device();
    Device(Device &&) noexcept;
    Device &operator=(Device &&) noexcept;
    Device(const Device &) = delete;
    Device &operator=(const Device &) = delete;

    static std::string default_name();

    DeviceInfo info() const;
    uint32_t read_register(uint32_t word) const;
    // The card's clock and its statistics (a timed card: "emu:design=2Is").
    CardStats stats() const;
    // Operation counts of ray `index` of the last ray transfer; throws
    // NotSupported unless the card is an "s" design that has it.
    RayOperations ray_operations(uint32_t index) const;
    // Reset the card (acknowledge checked, then 500 ms on a real card).
    // Scenes uploaded before are gone: their handles become invalid for use.
    void reset();

    Scene upload(const Mesh &mesh, const BuildOptions &opt = BuildOptions());
    Scene upload(const CompiledScene &compiled);

    // Nearest hits; any number of rays; results in order. A ray the card
    // cannot process (NaN, zero direction) is answered as a miss with its
    // error code; nothing throws for it.
    void intersect(const Scene &scene, const Ray *rays, Hit *hits, size_t n);
    std::vector<Hit> intersect(const Scene &scene, const std::vector<Ray> &rays);
    // Any hit in (0, tmax] (shadow rays): 1 occluded, 0 not.
    void occluded(const Scene &scene, const Ray *rays, uint8_t *out, size_t n);
    std::vector<uint8_t> occluded(const Scene &scene, const std::vector<Ray> &rays);

    // Asynchronous forms: the card works while the caller shades. The
    // buffers must stay alive until the future is ready.
    std::future<void> submit_intersect(const Scene &scene, const Ray *rays, Hit *hits, size_t n);
    std::future<void> submit_occluded(const Scene &scene, const Ray *rays, uint8_t *out,
                                      size_t n);

    // The raw transfer (what the thesis' processFunc does).
    void transfer(const Transfer &t);

    // Rays per card transfer used by intersect() (default: all, up to the
    // command limit of 16,777,215); smaller values trade throughput for
    // memory.
    void set_batch_limit(size_t rays);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace fpgray

#endif
