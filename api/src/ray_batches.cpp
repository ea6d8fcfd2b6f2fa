// SPDX-License-Identifier: MIT
// Rays on one card: packed into the card's ray units, one transfer per
// batch, each result checked (ray id, triangle, scene still there) and
// unpacked into Hit or the occlusion byte.
#include <algorithm>
#include <cstring>
#include <string>
#include <vector>

#include "device_ops.hpp"

namespace fpgray {
namespace detail {

namespace {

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

// Staging for one batch: on the stack for a few rays (the one-ray call of
// pbrt-fpgray allocates nothing), else per thread, kept between calls.
class Staging {
public:
    void size(size_t rays, size_t out_blocks)
    {
        if (rays <= kSmall && rays * out_blocks <= 2 * kSmall) {
            in_ = small_in_;
            out_ = small_out_;
            return;
        }
        thread_local std::vector<inIntersectRay> big_in;
        thread_local std::vector<fpg_block> big_out;
        if (big_in.size() < rays)
            big_in.resize(rays);
        if (big_out.size() < rays * out_blocks)
            big_out.resize(rays * out_blocks);
        in_ = big_in.data();
        out_ = big_out.data();
    }
    inIntersectRay *in() { return in_; }
    fpg_block *out() { return out_; }

private:
    static constexpr size_t kSmall = 16;
    inIntersectRay small_in_[kSmall];
    fpg_block small_out_[2 * kSmall];
    inIntersectRay *in_ = nullptr;
    fpg_block *out_ = nullptr;
};

// One card transfer per batch; each ray names its slot in its rayid
// (dedicated scene ids), so scenes need no CHGSCN per call and several
// scenes can be used concurrently. Every batch checks at run time that the
// scene is still on the card, so a job queued before a reset fails.
}  // namespace

void run_rays(Card &card, const SceneState &st, const Ray *rays, size_t n, bool occlusion,
              Hit *hits, uint8_t *occ, size_t batch_limit)
{
    const bool bary = !occlusion && (card.functions & FPG_FN_KDINT_BARY);
    const uint32_t op = occlusion ? ((card.functions & FPG_FN_KDOCC) ? FPG_OP_KDOCC : FPG_OP_KDINT)
                                  : (bary ? FPG_OP_KDINTB : FPG_OP_KDINT);
    const uint8_t out_blocks = bary ? FPG_KDINTB_OUT : FPG_KDINT_OUT;
    const size_t limit = std::max<size_t>(1, std::min<size_t>(batch_limit, card.max_rays[out_blocks]));
    const uint32_t slot_bits = st.slot << FPG_RAYID_SLOT_SHIFT;
    Staging stage;
    for (size_t at = 0; at < n; at += limit) {
        const size_t m = std::min(limit, n - at);
        stage.size(m, out_blocks);
        inIntersectRay *in = stage.in();
        fpg_block *out = stage.out();
        for (size_t i = 0; i < m; ++i) {
            const Ray &r = rays[at + i];
            inIntersectRay &x = in[i];
            x.rayid = slot_bits | uint32_t(i);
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
        t.offset = card.ray_offset[out_blocks];
        t.src = in;
        t.dst = out;
        t.timeout_ms = transfer_timeout_ms(m);
        card.transfer(t, &st.generation);
        for (size_t i = 0; i < m; ++i) {
            outIntersectRay o;
            std::memcpy(&o, &out[i * out_blocks], sizeof(o));
            if (o.rayid != (slot_bits | uint32_t(i)))
                throw Error(ErrorCode::DeviceError,
                            "result " + std::to_string(at + i) + " came back with ray id " +
                                std::to_string(o.rayid) + ": a result was lost or reordered");
            const bool failed = o.primitiveid >= FPG_PRIM_ERROR;
            const uint32_t code = failed ? (o.primitiveid & 0xffu) : 0;
            if (code == FPG_RAYERR_NO_SCENE)  // someone unloaded or reset it behind us
                throw_scene_lost("the card answered that slot " + std::to_string(st.slot) +
                                 " holds no scene");
            const bool is_hit = o.intersected == 1 && !failed;
            if (occlusion) {
                occ[at + i] = failed ? uint8_t(kOcclusionError | code)
                                     : (is_hit ? kOccluded : kNotOccluded);
                continue;
            }
            Hit &h = hits[at + i];
            h = Hit();
            h.t = o.rtmax;
            h.error = code;
            if (!is_hit)
                continue;
            if (o.primitiveid >= st.triangles)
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

}  // namespace detail
}  // namespace fpgray
