// SPDX-License-Identifier: MIT
// fpgray::Device: scenes in card RAM and slots, batched intersection over
// the backend's transfer, an asynchronous queue.
#include <sys/stat.h>

#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <thread>

#include "backend.hpp"
#include "fpgray/fpgray.hpp"

namespace fpgray {

namespace {

// First-fit allocator of card RAM lines; line 0 is the null pointer.
class LineAllocator {
public:
    void init(uint64_t lines)
    {
        free_.clear();
        if (lines > 1)
            free_[1] = lines - 1;
        total_ = lines;
    }
    bool alloc(uint64_t n, uint32_t *first)
    {
        for (auto it = free_.begin(); it != free_.end(); ++it) {
            if (it->second < n)
                continue;
            const uint64_t at = it->first, len = it->second;
            free_.erase(it);
            if (len > n)
                free_[at + n] = len - n;
            *first = uint32_t(at);
            return true;
        }
        return false;
    }
    void release(uint64_t at, uint64_t n)
    {
        auto next = free_.lower_bound(at);
        if (next != free_.end() && at + n == next->first) {
            n += next->second;
            next = free_.erase(next);
        }
        if (next != free_.begin()) {
            auto prev = std::prev(next);
            if (prev->first + prev->second == at) {
                prev->second += n;
                return;
            }
        }
        free_[at] = n;
    }
    uint64_t free_lines() const
    {
        uint64_t s = 0;
        for (const auto &f : free_)
            s += f.second;
        return s;
    }
    uint64_t total() const { return total_; }

private:
    std::map<uint64_t, uint64_t> free_;
    uint64_t total_ = 0;
};

bool file_exists(const std::string &p)
{
    struct stat st;
    return ::stat(p.c_str(), &st) == 0;
}

}  // namespace

// What scenes need to outlive a Device object: the card and its bookkeeping.
struct Core {
    std::unique_ptr<Backend> backend;
    std::mutex transfer_lock;  // one transfer at a time, in call order
    std::mutex book_lock;      // slots, RAM, generation
    LineAllocator ram;
    bool slot_used[FPG_SCENE_SLOTS] = {};
    uint64_t generation = 0;  // bumped by reset(): older scenes are gone
    uint32_t functions = 0;
    uint32_t outbuf_blocks = 0;
};

struct Scene::State {
    std::shared_ptr<Core> core;
    uint32_t slot = 0;
    uint32_t first_line = 0;
    size_t lines = 0;
    uint64_t generation = 0;
    BuildStats stats;
    std::vector<fpg_vertex> vertices;  // for barycentrics when KdINTB is absent

    ~State()
    {
        // unload the slot and give its RAM back; never throw from here
        if (!core)
            return;  // never got a slot
        std::lock_guard<std::mutex> book(core->book_lock);
        if (generation != core->generation)
            return;  // a reset took them already
        try {
            fpg_chgscn unload{};
            unload.slot = slot;
            std::lock_guard<std::mutex> xfer(core->transfer_lock);
            Transfer t;
            t.command = FPG_CMD(FPG_OP_CHGSCN, 1);
            t.read_pattern = FPG_CHGSCN_IN;
            t.src = &unload;
            core->backend->transfer(t);
        } catch (...) {
        }
        core->slot_used[slot] = false;
        core->ram.release(first_line, lines);
    }
};

uint32_t Scene::slot() const { return state_ ? state_->slot : 0; }
const BuildStats &Scene::stats() const
{
    static const BuildStats none;
    return state_ ? state_->stats : none;
}
size_t Scene::triangle_count() const { return state_ ? state_->vertices.size() / 3 : 0; }
uint32_t Scene::first_line() const { return state_ ? state_->first_line : 0; }
size_t Scene::ram_lines() const { return state_ ? state_->lines : 0; }

struct Device::Impl {
    std::shared_ptr<Core> core;
    std::string name;
    size_t batch_limit = FPG_CMD_MAX_UNITS;

    // the asynchronous queue: one worker, jobs in submission order
    std::mutex q_lock;
    std::condition_variable q_cv;
    std::deque<std::packaged_task<void()>> queue;
    std::thread worker;
    bool stopping = false;

    ~Impl()
    {
        {
            std::lock_guard<std::mutex> l(q_lock);
            stopping = true;
        }
        q_cv.notify_all();
        if (worker.joinable())
            worker.join();
    }

    std::future<void> enqueue(std::function<void()> fn)
    {
        std::packaged_task<void()> task(std::move(fn));
        auto fut = task.get_future();
        {
            std::lock_guard<std::mutex> l(q_lock);
            queue.push_back(std::move(task));
            if (!worker.joinable())
                worker = std::thread([this] { run_queue(); });
        }
        q_cv.notify_one();
        return fut;
    }

    void run_queue()
    {
        std::unique_lock<std::mutex> l(q_lock);
        for (;;) {
            q_cv.wait(l, [this] { return stopping || !queue.empty(); });
            if (queue.empty())
                return;  // stopping, and every job has run
            auto task = std::move(queue.front());
            queue.pop_front();
            l.unlock();
            task();
            l.lock();
        }
    }
};

std::string Device::default_name()
{
    if (const char *env = std::getenv("FPGRAY_DEVICE"))
        if (*env)
            return env;
    if (file_exists("/dev/fpgray0"))
        return "/dev/fpgray0";
    return "emu";
}

Device::Device(const std::string &name) : impl_(std::make_unique<Impl>())
{
    impl_->name = name.empty() ? default_name() : name;
    auto core = std::make_shared<Core>();
    if (impl_->name == "emu" || impl_->name.rfind("emu:", 0) == 0)
        core->backend = make_emu_backend(impl_->name);
    else if (impl_->name.find('/') != std::string::npos)
        core->backend = make_kernel_backend(impl_->name);
    else
        throw Error(ErrorCode::NoDevice, "unknown device '" + impl_->name +
                                             "': use \"emu\" or a path such as /dev/fpgray0");
    const DeviceInfo in = core->backend->info();
    core->functions = in.functions;
    core->outbuf_blocks = in.outbuf_blocks;
    core->ram.init(in.ram_lines);
    impl_->core = std::move(core);
}

Device::~Device() = default;
Device::Device(Device &&) noexcept = default;
Device &Device::operator=(Device &&) noexcept = default;

DeviceInfo Device::info() const { return impl_->core->backend->info(); }

uint32_t Device::read_register(uint32_t word) const
{
    return impl_->core->backend->read_register(word);
}

CardStats Device::stats() const
{
    Backend &b = *impl_->core->backend;
    CardStats s;
    const uint32_t status = b.read_register(FPG_REG_TM_STATUS);
    if (status == FPG_EMPTY_WORD || !(status & FPG_TM_STATUS_TIMED))
        return s;
    s.timed = true;
    s.statistics = (status & FPG_TM_STATUS_STATS) != 0;
    s.traversal_instances = int((status >> FPG_TM_STATUS_TRAV_SHIFT) & 0xff);
    s.intersection_instances = int((status >> FPG_TM_STATUS_ISECT_SHIFT) & 0xff);
    const uint32_t lo = b.read_register(FPG_REG_TM_CYCLES_LO);  // latches HI
    s.cycles = uint64_t(b.read_register(FPG_REG_TM_CYCLES_HI)) << 32 | lo;
    s.last_transfer_cycles = b.read_register(FPG_REG_TM_LAST_CYCLES);
    if (!s.statistics)
        return s;
    auto centi = [&](uint32_t w) { return b.read_register(w) / 100.0; };
    s.last_kdintersect_cycles = b.read_register(FPG_REG_TM_LAST_KD);
    s.raw_latency = centi(FPG_REG_TM_RAW_AVG);
    s.output_latency = centi(FPG_REG_TM_OUT_AVG);
    s.cache_latency = centi(FPG_REG_TM_CACHE_LAT);
    s.ram_latency = centi(FPG_REG_TM_RAM_LAT);
    s.hit_rate_pct = centi(FPG_REG_TM_HIT_AVG);
    s.max_in_flight = b.read_register(FPG_REG_TM_IN_FLIGHT);
    s.newray_stalls = b.read_register(FPG_REG_TM_NEWRAY_STALLS);
    s.stack_stalls = b.read_register(FPG_REG_TM_STACK_STALLS);
    s.fetch_stalls = b.read_register(FPG_REG_TM_FETCH_STALLS);
    const uint32_t n = std::min(b.read_register(FPG_REG_TM_FETCHERS), 64u);
    for (uint32_t k = 0; k < n; ++k) {
        const uint32_t f = b.read_register(FPG_REG_TM_FETCHER + k);
        FetcherStats fs;
        fs.kind = int(f >> FPG_TM_FETCHER_KIND_SHIFT);
        fs.instance = int((f >> FPG_TM_FETCHER_INST_SHIFT) & 0xff);
        fs.hit_rate_pct = (f & FPG_TM_FETCHER_RATE_MASK) / 100.0;
        s.fetchers.push_back(fs);
    }
    return s;
}

RayOperations Device::ray_operations(uint32_t index) const
{
    Backend &b = *impl_->core->backend;
    const uint32_t status = b.read_register(FPG_REG_TM_STATUS);
    if (status == FPG_EMPTY_WORD || !(status & FPG_TM_STATUS_STATS))
        throw Error(ErrorCode::NotSupported, "ray_operations: the card is not a timed \"s\" design");
    b.write_register(FPG_REG_TM_RAY_SELECT, index);
    uint32_t w[8];
    for (uint32_t k = 0; k < 8; ++k)
        w[k] = b.read_register(FPG_REG_TM_RAY_OPS + k);
    if (w[0] == FPG_EMPTY_WORD)
        throw Error(ErrorCode::InvalidArgument,
                    "ray_operations: ray " + std::to_string(index) + " is not in the last transfer");
    RayOperations r;
    r.t = w[0];
    r.i = w[1];
    r.nf = w[2];
    r.nfp = w[3];
    r.pf = w[4];
    r.l = w[5];
    r.c = w[6];
    r.latency = w[7];
    return r;
}

void Device::reset()
{
    Core &c = *impl_->core;
    std::lock_guard<std::mutex> book(c.book_lock);
    std::lock_guard<std::mutex> xfer(c.transfer_lock);
    c.backend->reset();
    c.generation++;
    std::fill(std::begin(c.slot_used), std::end(c.slot_used), false);
    c.ram.init(c.ram.total());
}

void Device::set_batch_limit(size_t rays)
{
    if (rays < 1 || rays > FPG_CMD_MAX_UNITS)
        throw Error(ErrorCode::InvalidArgument, "batch limit must be 1 .. 16,777,215 rays");
    impl_->batch_limit = rays;
}

void Device::transfer(const Transfer &t)
{
    std::lock_guard<std::mutex> xfer(impl_->core->transfer_lock);
    impl_->core->backend->transfer(t);
}

Scene Device::upload(const Mesh &mesh, const BuildOptions &opt)
{
    return upload(compile_scene(mesh, opt));
}

Scene Device::upload(const CompiledScene &cs)
{
    Core &c = *impl_->core;
    auto st = std::make_shared<Scene::State>();
    const size_t lines = cs.ram_lines();
    {
        std::lock_guard<std::mutex> book(c.book_lock);
        uint32_t slot = FPG_SCENE_SLOTS;
        for (uint32_t i = 0; i < FPG_SCENE_SLOTS; ++i)
            if (!c.slot_used[i]) {
                slot = i;
                break;
            }
        if (slot == FPG_SCENE_SLOTS)
            throw Error(ErrorCode::InvalidArgument,
                        "all 16 scene slots of the card are in use: release a Scene first");
        uint32_t first = 0;
        if (!c.ram.alloc(lines, &first))
            throw Error(ErrorCode::SceneTooLarge,
                        "the scene needs " + std::to_string(lines) + " RAM lines (" +
                            std::to_string(lines * 16 / (1024 * 1024)) + " MiB); the card has " +
                            std::to_string(c.ram.free_lines()) + " free of " +
                            std::to_string(c.ram.total()));
        c.slot_used[slot] = true;
        st->core = impl_->core;
        st->slot = slot;
        st->first_line = first;
        st->lines = lines;
        st->generation = c.generation;
    }
    st->stats = cs.stats();
    st->vertices = cs.vertices();

    fpg_chgscn scn;
    std::vector<fpg_block> image = cs.image(st->first_line, &scn);
    scn.slot = st->slot;
    // LOAD in pieces the command word can count (header + lines)
    const size_t max_lines = FPG_CMD_MAX_UNITS - 1;
    std::vector<fpg_block> piece;
    for (size_t at = 0; at < image.size(); at += max_lines) {
        const size_t n = std::min(max_lines, image.size() - at);
        piece.assign(n + 1, fpg_block{});
        piece[0].w[0] = st->first_line + uint32_t(at) - 1;
        std::memcpy(&piece[1], &image[at], n * sizeof(fpg_block));
        Transfer t;
        t.command = FPG_CMD(FPG_OP_LOAD, n + 1);
        t.read_pattern = FPG_LOAD_IN;
        t.write_pattern = FPG_LOAD_OUT;
        t.src = piece.data();
        transfer(t);
    }
    Transfer t;
    t.command = FPG_CMD(FPG_OP_CHGSCN, 1);
    t.read_pattern = FPG_CHGSCN_IN;
    t.src = &scn;
    transfer(t);
    Scene s;
    s.state_ = std::move(st);
    return s;
}

namespace {

void check_scene(const Scene::State *st, const Core *core)
{
    if (!st)
        throw Error(ErrorCode::InvalidArgument, "the scene is empty (not uploaded)");
    if (st->core.get() != core)
        throw Error(ErrorCode::InvalidArgument, "the scene belongs to another device");
    if (st->generation != core->generation)
        throw Error(ErrorCode::InvalidArgument, "the scene was lost by a reset of the card");
}

// The checks every batch call makes before it touches the card.
void check_batch(const Scene::State *st, const Core *core, const void *rays, const void *out,
                 size_t n, const char *what)
{
    check_scene(st, core);
    if (n && (!rays || !out))
        throw Error(ErrorCode::InvalidArgument, std::string(what) + ": null ray or result buffer");
}

// Barycentrics of a hit point, for cards without KdINTB.
void barycentrics(const fpg_vertex *v, const Ray &r, float t, float *u, float *w)
{
    double p[3], e1[3], e2[3], q[3];
    const double o[3] = {r.org[0], r.org[1], r.org[2]};
    for (int k = 0; k < 3; ++k) {
        const double a = (&v[0].x)[k], b = (&v[1].x)[k], c = (&v[2].x)[k];
        p[k] = o[k] + double(t) * r.dir[k];
        e1[k] = b - a;
        e2[k] = c - a;
        q[k] = p[k] - a;
    }
    const double d11 = e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2];
    const double d12 = e1[0] * e2[0] + e1[1] * e2[1] + e1[2] * e2[2];
    const double d22 = e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2];
    const double q1 = q[0] * e1[0] + q[1] * e1[1] + q[2] * e1[2];
    const double q2 = q[0] * e2[0] + q[1] * e2[1] + q[2] * e2[2];
    const double den = d11 * d22 - d12 * d12;
    *u = den != 0 ? float((d22 * q1 - d12 * q2) / den) : 0.f;
    *w = den != 0 ? float((d11 * q2 - d12 * q1) / den) : 0.f;
}

}  // namespace

namespace {
// One card transfer per batch; each ray names its slot in its rayid
// (dedicated scene ids), so scenes need no CHGSCN per call and several
// scenes can be used concurrently.
void run_rays(Core &core, const Scene::State &st, const Ray *rays, size_t n, bool occlusion,
                     Hit *hits, uint8_t *occ, size_t batch_limit)
{
    const bool bary = !occlusion && (core.functions & FPG_FN_KDINT_BARY);
    const uint32_t op = occlusion ? ((core.functions & FPG_FN_KDOCC) ? FPG_OP_KDOCC : FPG_OP_KDINT)
                                  : (bary ? FPG_OP_KDINTB : FPG_OP_KDINT);
    const uint8_t out_blocks = bary ? FPG_KDINTB_OUT : FPG_KDINT_OUT;
    std::vector<inIntersectRay> in;
    std::vector<fpg_block> out;
    for (size_t at = 0; at < n; at += batch_limit) {
        const size_t m = std::min(batch_limit, n - at);
        in.resize(m);
        out.resize(m * out_blocks);
        for (size_t i = 0; i < m; ++i) {
            const Ray &r = rays[at + i];
            inIntersectRay &x = in[i];
            x.rayid = (st.slot << FPG_RAYID_SLOT_SHIFT) | uint32_t(i);
            x.ox = r.org[0];
            x.oy = r.org[1];
            x.oz = r.org[2];
            x.dx = r.dir[0];
            x.dy = r.dir[1];
            x.dz = r.dir[2];
            x.rtmax = r.tmax;
        }
        Transfer t;
        t.command = FPG_CMD(op, m);
        t.arg = FPG_ARG_DEDICATED_SLOT;
        t.read_pattern = FPG_KDINT_IN;
        t.write_pattern = out_blocks;
        t.offset = 1;
        t.src = in.data();
        t.dst = out.data();
        {
            std::lock_guard<std::mutex> xfer(core.transfer_lock);
            core.backend->transfer(t);
        }
        for (size_t i = 0; i < m; ++i) {
            outIntersectRay o;
            std::memcpy(&o, &out[i * out_blocks], sizeof(o));
            const uint32_t want = (st.slot << FPG_RAYID_SLOT_SHIFT) | uint32_t(i);
            if (o.rayid != want)
                throw Error(ErrorCode::DeviceError,
                            "result " + std::to_string(at + i) + " came back with ray id " +
                                std::to_string(o.rayid) + ": a result was lost or reordered");
            const bool failed = o.primitiveid >= FPG_PRIM_ERROR;
            const bool is_hit = o.intersected == 1 && !failed;
            if (occlusion) {
                occ[at + i] = is_hit ? 1 : 0;
                continue;
            }
            Hit &h = hits[at + i];
            h = Hit();
            h.t = o.rtmax;
            h.error = failed ? (o.primitiveid & 0xffu) : 0;
            if (!is_hit)
                continue;
            if (o.primitiveid >= st.vertices.size() / 3)
                throw Error(ErrorCode::DeviceError,
                            "result " + std::to_string(at + i) + " names triangle " +
                                std::to_string(o.primitiveid) + " that the scene does not have");
            h.prim_id = o.primitiveid;
            if (bary) {
                fpg_hit_bary hb;
                std::memcpy(&hb, &out[i * out_blocks], sizeof(hb));
                h.u = hb.b1;
                h.v = hb.b2;
            } else {
                barycentrics(&st.vertices[3 * size_t(h.prim_id)], rays[at + i], h.t, &h.u, &h.v);
            }
        }
    }
}

}  // namespace

void Device::intersect(const Scene &scene, const Ray *rays, Hit *hits, size_t n)
{
    check_batch(scene.state_.get(), impl_->core.get(), rays, hits, n, "intersect");
    run_rays(*impl_->core, *scene.state_, rays, n, false, hits, nullptr, impl_->batch_limit);
}

std::vector<Hit> Device::intersect(const Scene &scene, const std::vector<Ray> &rays)
{
    std::vector<Hit> hits(rays.size());
    intersect(scene, rays.data(), hits.data(), rays.size());
    return hits;
}

void Device::occluded(const Scene &scene, const Ray *rays, uint8_t *out, size_t n)
{
    check_batch(scene.state_.get(), impl_->core.get(), rays, out, n, "occluded");
    run_rays(*impl_->core, *scene.state_, rays, n, true, nullptr, out, impl_->batch_limit);
}

std::vector<uint8_t> Device::occluded(const Scene &scene, const std::vector<Ray> &rays)
{
    std::vector<uint8_t> out(rays.size());
    occluded(scene, rays.data(), out.data(), rays.size());
    return out;
}

std::future<void> Device::submit_intersect(const Scene &scene, const Ray *rays, Hit *hits,
                                           size_t n)
{
    check_batch(scene.state_.get(), impl_->core.get(), rays, hits, n, "submit_intersect");
    // the scene stays loaded until the job has run
    auto core = impl_->core;
    auto st = scene.state_;
    const size_t limit = impl_->batch_limit;
    return impl_->enqueue(
        [core, st, rays, hits, n, limit] { run_rays(*core, *st, rays, n, false, hits, nullptr, limit); });
}

std::future<void> Device::submit_occluded(const Scene &scene, const Ray *rays, uint8_t *out,
                                          size_t n)
{
    check_batch(scene.state_.get(), impl_->core.get(), rays, out, n, "submit_occluded");
    auto core = impl_->core;
    auto st = scene.state_;
    const size_t limit = impl_->batch_limit;
    return impl_->enqueue(
        [core, st, rays, out, n, limit] { run_rays(*core, *st, rays, n, true, nullptr, out, limit); });
}

}  // namespace fpgray
