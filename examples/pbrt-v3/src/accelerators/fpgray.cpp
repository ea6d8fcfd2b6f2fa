// fpgray project, examples/pbrt-v3: Accelerator "fpgray" (docs/pbrt.md).
//
// The scene's triangles go to the card in pbrt's primitive order (card
// primitive id = index among the triangles); the card builds pbrt's k-d tree
// over them and answers each Intersect / IntersectP. The SurfaceInteraction
// is then built by pbrt's own Triangle code from the card's hit, so shading
// sees what it would see with "kdtree". Primitives the card cannot answer
// (other shapes, alpha-masked triangles, instances) stay with a pbrt
// KdTreeAccel, and the accelerator says so once on stderr.
//
// "string mode" "batched": the integrators' hook (FPGRayTraceTileCameraRays)
// traces a tile's camera rays in one library call before the integrator
// asks for them one by one; "one-ray" (the default) is the thesis' usage.
//
// The in-process card model (device "emu...") traces on the thread that
// calls it, and one card takes one transfer at a time, as the hardware
// does: so that pbrt's render threads do not take turns on one card, the
// accelerator opens one in-process card per render thread ("integer
// cards", default pbrt's thread count) with the same compiled scene, and
// each thread calls its own. A card behind the driver is one card.
//
// "string dump" "DIR": pbrt's own KdTreeAccel over the same triangles
// answers instead, and every ray with its result is recorded in
// DUMP-FORMAT (shared/scenes/DUMP-FORMAT.md) for fpgray-synthbench and
// pbrt-dump-check, with where each tile's rays begin (tiles.txt, for
// fpgray-explore --render-threads).

#include "accelerators/fpgray.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <unistd.h>
#include <cstring>
#include <atomic>
#include <deque>
#include <fstream>
#include <mutex>
#include <unordered_map>

#include <fpgray/fpgray.hpp>

#include "accelerators/kdtreeaccel.h"
#include "camera.h"
#include "interaction.h"
#include "parallel.h"
#include "paramset.h"
#include "sampler.h"
#include "scene.h"
#include "shapes/triangle.h"

namespace pbrt {

namespace {

// One 48-byte DUMP-FORMAT ray record.
struct DumpRecord {
    float org[3], tnear, dir[3], tfar;
    float t;
    uint32_t prim;
    float u, v;
};
static_assert(sizeof(DumpRecord) == 48, "DUMP-FORMAT record");

// Rays of one kind, kept in memory and written when the render ends.
class RayLog {
  public:
    void Add(const DumpRecord &r) {
        std::lock_guard<std::mutex> lock(mutex_);
        records_.push_back(r);
    }
    // flags: bit0 closest-hit reference, bit1 occlusion reference
    bool Write(const std::string &path, uint32_t flags) const {
        std::ofstream out(path, std::ios::binary);
        const char magic[8] = {'R', 'T', 'R', 'A', 'Y', 'S', '1', 0};
        const uint32_t head[6] = {uint32_t(records_.size()), 48, flags, 1, 0, 0};
        out.write(magic, 8);
        out.write(reinterpret_cast<const char *>(head), sizeof(head));
        out.write(reinterpret_cast<const char *>(records_.data()),
                  std::streamsize(records_.size() * sizeof(DumpRecord)));
        return bool(out);
    }
    size_t Size() const {
        std::lock_guard<std::mutex> lock(mutex_);
        return records_.size();
    }

  private:
    mutable std::mutex mutex_;
    std::vector<DumpRecord> records_;
};

// pbrt's tree as built, for pbrt-dump-check to compare with the card's
// scene compiler: "PBRTKD1\0", u32 nodes, u32 indices, then per node its
// two 32-bit words (split or primitive or offset; flags | n << 2), then the
// primitive indices.
void WriteTree(const KdTreeAccel &kd, const std::string &path) {
    int n = 0;
    const void *nodes = kd.NodeRecords(&n);
    const std::vector<int> &idx = kd.PrimitiveIndices();
    std::ofstream out(path, std::ios::binary);
    const char magic[8] = {'P', 'B', 'R', 'T', 'K', 'D', '1', 0};
    const uint32_t head[2] = {uint32_t(n), uint32_t(idx.size())};
    out.write(magic, 8);
    out.write(reinterpret_cast<const char *>(head), sizeof(head));
    out.write(static_cast<const char *>(nodes), std::streamsize(8) * n);
    out.write(reinterpret_cast<const char *>(idx.data()),
              std::streamsize(idx.size() * sizeof(int)));
    if (!out) Error("fpgray: cannot write %s", path.c_str());
}

DumpRecord RecordOf(const Ray &ray) {
    DumpRecord r;
    r.org[0] = ray.o.x; r.org[1] = ray.o.y; r.org[2] = ray.o.z;
    r.dir[0] = ray.d.x; r.dir[1] = ray.d.y; r.dir[2] = ray.d.z;
    r.tnear = 0;
    r.tfar = ray.tMax;
    r.t = INFINITY;
    r.prim = 0xffffffffu;
    r.u = r.v = 0;
    return r;
}

// The card's triangles: world-space vertices, three of their own each, so
// that triangle i (card primitive id i) is pbrt's i-th triangle primitive.
fpgray::Mesh CardMesh(const std::vector<const Triangle *> &tris) {
    fpgray::Mesh mesh;
    mesh.positions.reserve(9 * tris.size());
    mesh.indices.reserve(3 * tris.size());
    for (const Triangle *t : tris)
        for (int k = 0; k < 3; ++k) {
            const Point3f &p = t->Vertex(k);
            mesh.indices.push_back(uint32_t(mesh.positions.size() / 3));
            mesh.positions.insert(mesh.positions.end(), {p.x, p.y, p.z});
        }
    return mesh;
}

// An in-process card ("emu", "emu:options"), not a driver's card or a group.
bool InProcessCard(const std::string &name) {
    return (name == "emu" || name.rfind("emu:", 0) == 0) && name.find('+') == std::string::npos;
}

// The name of in-process card k of n made from the user's spec: distinct
// cards (card=K) with one thread each unless the spec says otherwise (its
// own keys come later and win): pbrt's render threads are the parallelism,
// a card's own batch threads would only compete with them for the cores.
std::string NthInProcessCard(const std::string &spec, int k) {
    const std::string own = spec.size() > 4 ? "," + spec.substr(4) : "";
    return "emu:card=" + std::to_string(k) + ",threads=1" + own;
}

fpgray::Ray CardRay(const Ray &ray) {
    return fpgray::Ray{{ray.o.x, ray.o.y, ray.o.z}, {ray.d.x, ray.d.y, ray.d.z}, ray.tMax};
}

// the same ray to the bit (origin, direction, extent): the same answer
bool SameRay(const fpgray::Ray &a, const fpgray::Ray &b) {
    return std::memcmp(a.org, b.org, sizeof a.org) == 0 &&
           std::memcmp(a.dir, b.dir, sizeof a.dir) == 0 &&
           std::memcmp(&a.tmax, &b.tmax, sizeof a.tmax) == 0;
}

class FPGRayAccel;

// What one accelerator did on one thread. Plain counters on the hot path:
// atomics shared by pbrt's threads would bounce one cache line between the
// cores on every ray. Summed when the accelerator is destroyed.
struct Counts {
    size_t card = 0;  // the card this thread calls
    uint64_t isect = 0, occl = 0, errors = 0, bary_card = 0, rejected = 0;
    uint64_t ahead_calls = 0, ahead_rays = 0, ahead_used = 0;
    void Add(const Counts &o) {
        isect += o.isect; occl += o.occl; errors += o.errors;
        bary_card += o.bary_card; rejected += o.rejected;
        ahead_calls += o.ahead_calls; ahead_rays += o.ahead_rays;
        ahead_used += o.ahead_used;
    }
};
std::atomic<uint64_t> next_serial{1};

// Batched mode: the camera rays of the tile this thread renders, traced
// ahead, and the next one Intersect expects. Per thread, since pbrt renders
// one tile per thread at a time.
struct TracedAhead {
    uint64_t owner = 0;  // the accelerator's serial (an address may be reused)
    std::vector<fpgray::Ray> rays;
    std::vector<fpgray::Hit> hits;
    size_t next = 0;
};
thread_local TracedAhead traced_ahead;
// pbrt makes an object instance's aggregate with the scene's accelerator
// too, before the scene's own (MakeScene comes last): the newest dumping
// accelerator owns the dump directory, so the dump holds the scene's
// top-level triangles and rays (instanced objects are not dumped).
std::atomic<const FPGRayAccel *> dump_owner{nullptr};

class FPGRayAccel : public Aggregate {
  public:
    FPGRayAccel(std::vector<std::shared_ptr<Primitive>> prims, const ParamSet &ps);
    ~FPGRayAccel();
    Bounds3f WorldBound() const { return bounds_; }
    bool Intersect(const Ray &ray, SurfaceInteraction *isect) const;
    bool IntersectP(const Ray &ray) const;
    bool Batched() const { return batched_ && !devs_.empty(); }
    // the dump mode's accelerator that owns the dump (pbrt_kd_ is made only
    // when a dump is asked for)
    bool Dumping() const { return pbrt_kd_ && dump_owner == this; }
    // dump mode: a tile starts here (tiles.txt, for fpgray-explore's
    // --render-threads: which rays belong to which tile)
    void MarkTile(const Bounds2i &tile) const;
    // batched mode: trace these ahead for this thread's Intersect calls
    void TraceAhead(std::vector<fpgray::Ray> &&rays) const;

  private:
    bool CardIntersect(const Ray &ray, SurfaceInteraction *isect) const;
    bool DumpIntersect(const Ray &ray, SurfaceInteraction *isect) const;
    void CardError(uint32_t code) const;
    void WriteTiles(const std::string &path) const;
    // the card of the calling render thread (pbrt's ThreadIndex), so that
    // no two render threads share one (while there are as many cards)
    size_t MyCard() const {
        return devs_.size() == 1 ? 0 : size_t(ThreadIndex) % devs_.size();
    }

    // the card's primitives: triangle i is card primitive i
    std::vector<std::shared_ptr<Primitive>> tris_;
    std::vector<const GeometricPrimitive *> geo_;
    std::vector<const Triangle *> shape_;
    std::unordered_map<const Primitive *, uint32_t> id_of_;
    std::shared_ptr<Primitive> rest_;       // what the card cannot answer
    std::shared_ptr<KdTreeAccel> pbrt_kd_;  // dump mode: pbrt's answer
    Bounds3f bounds_;
    // the cards and the scene on each (devs_[k] holds scenes_[k])
    std::vector<std::unique_ptr<fpgray::Device>> devs_;
    std::vector<fpgray::Scene> scenes_;
    std::string dump_dir_;
    bool batched_ = false;
    mutable RayLog dump_isect_, dump_occl_;
    struct TileMark {
        size_t isect, occl;  // the tile's first ray in each dump
        Bounds2i tile;
    };
    mutable std::mutex tiles_mutex_;
    mutable std::vector<TileMark> tiles_;
    mutable std::mutex err_mutex_;
    mutable uint32_t errors_seen_ = 0;  // bit per fpgray::kRay* code reported
    // this thread's counts (found by serial: an address can be reused by
    // the next accelerator, a serial is not)
    Counts &MyCounts() const;
    const uint64_t serial_ = next_serial++;
    mutable std::mutex counts_mutex_;
    mutable std::deque<Counts> counts_;  // one per thread; stable addresses
};

FPGRayAccel::FPGRayAccel(std::vector<std::shared_ptr<Primitive>> prims,
                         const ParamSet &ps) {
    const int isectCost = ps.FindOneInt("intersectcost", 80);
    const int travCost = ps.FindOneInt("traversalcost", 1);
    const Float emptyBonus = ps.FindOneFloat("emptybonus", 0.5f);
    const int maxPrims = ps.FindOneInt("maxprims", 1);
    const int maxDepth = ps.FindOneInt("maxdepth", -1);
    const std::string device = ps.FindOneString("device", "");
    const int cards = ps.FindOneInt("cards", 0);  // 0: one per render thread (in-process)
    dump_dir_ = ps.FindOneString("dump", "");
    const std::string mode = ps.FindOneString("mode", "one-ray");
    if (mode != "one-ray" && mode != "batched") {
        // _exit: exit() would wait for pbrt's worker threads forever
        fprintf(stderr, "fpgray: unknown \"string mode\" \"%s\": use \"one-ray\" or "
                        "\"batched\"\n", mode.c_str());
        fflush(stderr);
        _exit(1);
    }
    batched_ = mode == "batched";
    if (cards < 0) {
        fprintf(stderr, "fpgray: \"integer cards\" %d: use 1 or more (0: one in-process "
                        "card per render thread)\n", cards);
        fflush(stderr);
        _exit(1);
    }

    std::vector<std::shared_ptr<Primitive>> rest;
    size_t alpha = 0, other = 0;
    for (auto &p : prims) {
        bounds_ = Union(bounds_, p->WorldBound());
        auto *gp = dynamic_cast<const GeometricPrimitive *>(p.get());
        auto *tri = gp ? dynamic_cast<const Triangle *>(gp->GetShape()) : nullptr;
        if (tri && !tri->HasAlphaMask()) {
            id_of_[p.get()] = uint32_t(tris_.size());
            tris_.push_back(p);
            geo_.push_back(gp);
            shape_.push_back(tri);
        } else {
            (tri ? alpha : other)++;
            rest.push_back(p);
        }
    }
    if (!rest.empty()) {
        fprintf(stderr,
                "fpgray: %zu primitive(s) stay with pbrt's kdtree (%zu alpha-masked "
                "triangles, %zu other shapes or instances); %zu triangles on the card\n",
                rest.size(), alpha, other, tris_.size());
        rest_ = std::make_shared<KdTreeAccel>(std::move(rest), isectCost, travCost,
                                              emptyBonus, maxPrims, maxDepth);
    }
    if (tris_.empty()) return;

    if (!dump_dir_.empty()) {
        if (dump_owner.exchange(this))
            fprintf(stderr, "fpgray: an object instance's triangles are not dumped; "
                            "the scene's own are\n");
        // pbrt's own tree over exactly the card's triangles
        pbrt_kd_ = std::make_shared<KdTreeAccel>(tris_, isectCost, travCost, emptyBonus,
                                                 maxPrims, maxDepth);
        const fpgray::Mesh mesh = CardMesh(shape_);
        try {
            fpgray::save_mesh_bin(mesh, dump_dir_ + "/mesh.bin");
        } catch (const fpgray::Error &e) {
            // a dump was asked for: rendering without it would lose it.
            // _exit: exit() would wait for pbrt's worker threads forever
            fprintf(stderr, "fpgray: cannot dump to \"%s\": %s\n", dump_dir_.c_str(),
                    e.what());
            fflush(stderr);
            _exit(1);
        }
        WriteTree(*pbrt_kd_, dump_dir_ + "/kdtree.bin");
        fprintf(stderr, "fpgray: dumping to %s: %zu triangles, pbrt's kdtree answers\n",
                dump_dir_.c_str(), tris_.size());
        return;
    }

    const fpgray::Mesh mesh = CardMesh(shape_);
    fpgray::BuildOptions opt;
    opt.isect_cost = isectCost;
    opt.traversal_cost = travCost;
    opt.empty_bonus = emptyBonus;
    opt.max_prims = maxPrims;
    opt.max_depth = maxDepth;
    // the user's device, or one in-process card per render thread
    const std::string name = device.empty() ? fpgray::Device::default_name() : device;
    const int ncards = !InProcessCard(name) ? 1 : cards ? cards : MaxThreadIndex();
    try {
        if (ncards == 1) {
            devs_.emplace_back(new fpgray::Device(device));
            scenes_.push_back(devs_[0]->upload(mesh, opt));
        } else {
            // the tree is built once; every card gets its image
            const fpgray::CompiledScene compiled = fpgray::compile_scene(mesh, opt);
            for (int k = 0; k < ncards; ++k) {
                devs_.emplace_back(new fpgray::Device(NthInProcessCard(name, k)));
                scenes_.push_back(devs_.back()->upload(compiled));
            }
        }
        // The in-process card makes its host-side copy of a scene (the
        // fast traversal's layout, emulator/core/kd_host_scene.h) at the
        // scene's first ray: one ray per card now puts that into the scene
        // build, as pbrt's own tree build is, not into the first tiles of
        // every render thread. It leaves the bounds, so it misses.
        const fpgray::Ray probe{{bounds_.pMax.x + 1, bounds_.pMax.y + 1, bounds_.pMax.z + 1},
                                {1, 1, 1}, INFINITY};
        for (size_t k = 0; k < devs_.size(); ++k) {
            fpgray::Hit h;
            devs_[k]->intersect(scenes_[k], &probe, &h, 1);
        }
    } catch (const fpgray::Error &e) {
        Error("fpgray: %s; using pbrt's kdtree for the whole scene", e.what());
        devs_.clear();
        scenes_.clear();
        pbrt_kd_ = std::make_shared<KdTreeAccel>(tris_, isectCost, travCost, emptyBonus,
                                                 maxPrims, maxDepth);
        return;
    }
    const fpgray::BuildStats &st = scenes_[0].stats();
    const fpgray::DeviceInfo info = devs_[0]->info();
    fprintf(stderr,
            "fpgray: %s (%s): %zu triangles, %zu nodes, depth %d, built in %.2f s; %s%s\n",
            info.name.c_str(), info.backend.c_str(), st.triangles, st.nodes, st.depth,
            st.build_seconds,
            batched_ ? "batched (each tile's camera rays in one call)" : "one ray per call",
            ncards > 1 ? ("; " + std::to_string(ncards) +
                          " in-process cards, one per render thread").c_str() : "");
}

FPGRayAccel::~FPGRayAccel() {
    if (Dumping()) {
        const bool ok = dump_isect_.Write(dump_dir_ + "/intersect.rays", 1) &&
                        dump_occl_.Write(dump_dir_ + "/occlusion.rays", 2);
        fprintf(stderr, "fpgray: %s %zu intersect and %zu occlusion rays to %s\n",
                ok ? "wrote" : "FAILED to write", dump_isect_.Size(), dump_occl_.Size(),
                dump_dir_.c_str());
        WriteTiles(dump_dir_ + "/tiles.txt");
    }
    Counts n;
    for (const Counts &c : counts_) n.Add(c);
    if (!devs_.empty())
        fprintf(stderr,
                "fpgray: card answered %llu intersect and %llu occlusion rays; %llu ray "
                "errors; %llu hits with the card's barycentrics alone; %llu hits "
                "rejected by pbrt's triangle after the card\n",
                (unsigned long long)n.isect, (unsigned long long)n.occl,
                (unsigned long long)n.errors, (unsigned long long)n.bary_card,
                (unsigned long long)n.rejected);
    if (devs_.size() > 1) {
        // which card answered how many rays: each render thread its own
        std::vector<uint64_t> per(devs_.size(), 0);
        for (const Counts &c : counts_) per[c.card] += c.isect + c.occl;
        std::string list;
        for (uint64_t r : per) list += (list.empty() ? "" : ", ") + std::to_string(r);
        fprintf(stderr, "fpgray: rays per card: %s\n", list.c_str());
    }
    if (!devs_.empty() && batched_ && n.ahead_calls)
        fprintf(stderr,
                "fpgray: batched: %llu camera rays traced ahead in %llu calls, %llu of them "
                "answered an Intersect\n",
                (unsigned long long)n.ahead_rays, (unsigned long long)n.ahead_calls,
                (unsigned long long)n.ahead_used);
    else if (!devs_.empty() && batched_)
        // an object instance's aggregate is never asked for camera rays
        fprintf(stderr,
                "fpgray: batched: no rays traced ahead here (an object instance's "
                "triangles, or an integrator without the hook: sppm, mlt)\n");
}

Counts &FPGRayAccel::MyCounts() const {
    thread_local std::vector<std::pair<uint64_t, Counts *>> mine;
    for (const auto &m : mine)
        if (m.first == serial_) return *m.second;
    std::lock_guard<std::mutex> lock(counts_mutex_);
    counts_.emplace_back();
    counts_.back().card = devs_.empty() ? 0 : MyCard();
    mine.emplace_back(serial_, &counts_.back());
    return counts_.back();
}

void FPGRayAccel::CardError(uint32_t code) const {
    ++MyCounts().errors;
    std::lock_guard<std::mutex> lock(err_mutex_);
    const uint32_t bit = 1u << (code & 31);
    if (errors_seen_ & bit) return;
    errors_seen_ |= bit;
    Error("fpgray: the card could not process a ray (error 0x%02x); it is "
          "answered as a miss (counted at exit)", code);
}

// The card's nearest hit, then pbrt's interaction for it.
bool FPGRayAccel::CardIntersect(const Ray &ray, SurfaceInteraction *isect) const {
    const fpgray::Ray r = CardRay(ray);
    fpgray::Hit h;
    Counts &c = MyCounts();
    TracedAhead &ahead = traced_ahead;
    if (ahead.owner == serial_ && ahead.next < ahead.rays.size() &&
        SameRay(ahead.rays[ahead.next], r)) {
        h = ahead.hits[ahead.next++];
        ++c.ahead_used;
    } else {
        const size_t k = MyCard();
        devs_[k]->intersect(scenes_[k], &r, &h, 1);
    }
    ++c.isect;
    if (h.error) CardError(h.error);
    if (!h.hit()) return false;
    const Triangle *tri = shape_[h.prim_id];
    // The card returns t, b1, b2; pbrt's interpolation also wants b0 =
    // e0/det, which 1 - b1 - b2 does not reproduce bit for bit. pbrt's own
    // hit test of this one triangle gives it; if that test does not agree
    // with the card's t, b1, b2 to the bit, the card's values are used.
    Float t, b[3];
    if (!tri->HitTest(ray, &t, b) || t != h.t || b[1] != h.u || b[2] != h.v) {
        b[0] = 1 - h.u - h.v;
        b[1] = h.u;
        b[2] = h.v;
        ++c.bary_card;
    }
    if (!tri->InteractionFromHit(ray, b, isect)) {
        ++c.rejected;
        return false;
    }
    geo_[h.prim_id]->FinishIntersect(ray, h.t, isect);
    return true;
}

// pbrt's kdtree answers; the ray and the answer are recorded.
bool FPGRayAccel::DumpIntersect(const Ray &ray, SurfaceInteraction *isect) const {
    DumpRecord rec = RecordOf(ray);
    const Ray orig = ray;
    const bool hit = pbrt_kd_->Intersect(ray, isect);
    if (hit) {
        const uint32_t id = id_of_.at(isect->primitive);
        Float t, b[3];
        // the same test again for the barycentrics pbrt does not keep
        if (!shape_[id]->HitTest(orig, &t, b) || t != ray.tMax)
            LOG(FATAL) << "fpgray: pbrt's triangle test is not repeatable";
        rec.t = ray.tMax;
        rec.prim = id;
        rec.u = b[1];
        rec.v = b[2];
    }
    if (Dumping()) dump_isect_.Add(rec);
    return hit;
}

void FPGRayAccel::TraceAhead(std::vector<fpgray::Ray> &&rays) const {
    TracedAhead &ahead = traced_ahead;
    ahead.owner = serial_;
    ahead.next = 0;
    ahead.rays = std::move(rays);
    ahead.hits.resize(ahead.rays.size());
    if (ahead.rays.empty()) return;
    const size_t k = MyCard();
    devs_[k]->intersect(scenes_[k], ahead.rays.data(), ahead.hits.data(), ahead.rays.size());
    Counts &c = MyCounts();
    ++c.ahead_calls;
    c.ahead_rays += ahead.rays.size();
}

bool FPGRayAccel::Intersect(const Ray &ray, SurfaceInteraction *isect) const {
    bool hit = false;
    if (!tris_.empty())
        hit = pbrt_kd_ ? DumpIntersect(ray, isect) : CardIntersect(ray, isect);
    // the rest sees the ray shortened to the card's hit (ray.tMax)
    if (rest_ && rest_->Intersect(ray, isect)) hit = true;
    return hit;
}

bool FPGRayAccel::IntersectP(const Ray &ray) const {
    if (!tris_.empty()) {
        bool occluded;
        if (pbrt_kd_) {
            occluded = pbrt_kd_->IntersectP(ray);
            if (Dumping()) {
                DumpRecord rec = RecordOf(ray);
                if (occluded) {
                    rec.t = 0;
                    rec.prim = 0;
                }
                dump_occl_.Add(rec);
            }
        } else {
            const fpgray::Ray r = CardRay(ray);
            uint8_t o = 0;
            const size_t k = MyCard();
            devs_[k]->occluded(scenes_[k], &r, &o, 1);
            ++MyCounts().occl;
            occluded = o != 0;
        }
        if (occluded) return true;
    }
    return rest_ && rest_->IntersectP(ray);
}

}  // namespace

void FPGRayAccel::MarkTile(const Bounds2i &tile) const {
    std::lock_guard<std::mutex> lock(tiles_mutex_);
    tiles_.push_back({dump_isect_.Size(), dump_occl_.Size(), tile});
}

// One line a tile, in the order the tiles started: its first intersect and
// occlusion ray (index into intersect.rays, occlusion.rays) and its pixel
// bounds. Rendered with one thread, a tile's rays are those up to the next
// tile's first; with several, the rays of the tiles in progress interleave
// and the marks only say when each tile started.
void FPGRayAccel::WriteTiles(const std::string &path) const {
    std::ofstream out(path);
    out << "# fpgray tiles: first_intersect_ray first_occlusion_ray x0 y0 x1 y1\n";
    for (const TileMark &m : tiles_)
        out << m.isect << ' ' << m.occl << ' ' << m.tile.pMin.x << ' ' << m.tile.pMin.y
            << ' ' << m.tile.pMax.x << ' ' << m.tile.pMax.y << '\n';
    if (!out) fprintf(stderr, "fpgray: FAILED to write %s\n", path.c_str());
}

std::shared_ptr<Primitive> CreateFPGRayAccelerator(
    std::vector<std::shared_ptr<Primitive>> prims, const ParamSet &ps) {
    return std::make_shared<FPGRayAccel>(std::move(prims), ps);
}

void FPGRayTraceTileCameraRays(const Scene &scene, Sampler &sampler, int seed,
                               const Camera &camera, const Bounds2i &tile,
                               const Bounds2i &pixelBounds, bool tracedIfBlack) {
    const auto *accel = dynamic_cast<const FPGRayAccel *>(scene.GetAggregate());
    if (!accel) return;
    if (accel->Dumping()) accel->MarkTile(tile);
    if (!accel->Batched()) return;
    // The integrator's own sequence: StartPixel (also outside pixelBounds,
    // which keeps RNG-based samplers in step), then per sample the camera
    // sample pFilm (2D), time (1D), pLens (2D) and the ray. A global
    // sampler (sobol, halton) repeats it exactly; a pixel sampler's later
    // pixels depend on what the integrator drew before, and those rays
    // simply find no match.
    std::unique_ptr<Sampler> ahead = sampler.Clone(seed);
    std::vector<fpgray::Ray> rays;
    rays.reserve(size_t(tile.Area()) * size_t(ahead->samplesPerPixel));
    for (Point2i pixel : tile) {
        ahead->StartPixel(pixel);
        if (!InsideExclusive(pixel, pixelBounds)) continue;
        do {
            const CameraSample cs = ahead->GetCameraSample(pixel);
            RayDifferential ray;
            const Float weight = camera.GenerateRayDifferential(cs, &ray);
            if (weight > 0 || tracedIfBlack) rays.push_back(CardRay(ray));
        } while (ahead->StartNextSample());
    }
    accel->TraceAhead(std::move(rays));
}

}  // namespace pbrt
