// SPDX-License-Identifier: MIT
#include "card_rig.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>

#include "fpgray/schedule.h"

namespace fpgtest {

fpg_card_config default_config()
{
    fpg_card_config cfg;
    fpg_card_config_default(&cfg);
    cfg.ram_lines = 1u << 22;  // 64 MiB is plenty for the test scenes
    return cfg;
}

CardRig::CardRig(const fpg_card_config &cfg) : card_(fpg_card_new(&cfg, 0))
{
    if (!card_)
        throw std::runtime_error("fpg_card_new failed");
}

CardRig::~CardRig() { fpg_card_free(card_); }

std::vector<fpg_block> CardRig::transfer(uint32_t opcode, uint32_t units, uint32_t arg,
                                         const std::vector<fpg_block> &in, uint32_t rd,
                                         uint32_t wr, uint32_t offset)
{
    fpg_sched s;
    const uint32_t cmd = FPG_CMD(opcode, units);
    int rc = fpg_sched_init(&s, cmd, rd, wr, offset, reg(FPG_REG_OUTBUF_SIZE));
    if (rc != FPG_SCHED_OK)
        throw std::runtime_error("schedule refused: " + std::to_string(rc));
    std::vector<fpg_block> stream(s.in_blocks);
    std::memset(stream.data(), 0, stream.size() * sizeof(fpg_block));
    stream[0].w[0] = cmd;
    stream[0].w[1] = arg;
    if (in.size() < s.in_blocks - 1)
        throw std::runtime_error("transfer: not enough input blocks");
    if (s.in_blocks > 1)
        std::memcpy(&stream[1], in.data(), (s.in_blocks - 1) * sizeof(fpg_block));

    std::vector<fpg_block> out(s.out_blocks);
    std::vector<fpg_block> period(FPG_DMA_PERIOD_BLOCKS);
    fpg_sched_iter it{};
    fpg_period pr{}, pw{};
    while (fpg_sched_next(&s, &it, &pr, &pw)) {
        if (pr.active) {
            std::memset(period.data(), 0, period.size() * sizeof(fpg_block));
            std::memcpy(period.data(), &stream[pr.first_block], pr.data_blocks * sizeof(fpg_block));
            EXPECT_EQ(fpg_card_write(card_, period.data(), period.size()), period.size());
        }
        if (pw.active) {
            size_t got = fpg_card_read(card_, period.data(), period.size());
            EXPECT_EQ(got, period.size()) << "short read in write period " << pw.index;
            std::memcpy(&out[pw.first_block], period.data(), pw.data_blocks * sizeof(fpg_block));
        }
    }
    return out;
}

void CardRig::load(uint32_t first_line, const std::vector<fpg_block> &lines)
{
    std::vector<fpg_block> in(lines.size() + 1);
    std::memset(&in[0], 0, sizeof(fpg_block));
    in[0].w[0] = first_line - 1;
    std::memcpy(&in[1], lines.data(), lines.size() * sizeof(fpg_block));
    transfer(FPG_OP_LOAD, uint32_t(in.size()), 0, in, FPG_LOAD_IN, FPG_LOAD_OUT);
}

std::vector<fpg_block> CardRig::store(uint32_t line, uint32_t n)
{
    return transfer(FPG_OP_STORE, n, line, {}, FPG_STORE_IN, FPG_STORE_OUT);
}

void CardRig::chgscn(const std::vector<fpg_chgscn> &units)
{
    std::vector<fpg_block> in(units.size() * FPG_CHGSCN_IN);
    std::memcpy(in.data(), units.data(), units.size() * sizeof(fpg_chgscn));
    transfer(FPG_OP_CHGSCN, uint32_t(units.size()), 0, in, FPG_CHGSCN_IN, FPG_CHGSCN_OUT);
}

void CardRig::load_image(const CardImage &img, uint32_t slot)
{
    load(img.first_line, img.lines);
    fpg_chgscn s = img.scn;
    s.slot = slot;
    chgscn({s});
}

inIntersectRay card_ray(const TestRay &r, uint32_t id)
{
    inIntersectRay in{};
    in.ox = r.o[0];
    in.oy = r.o[1];
    in.oz = r.o[2];
    in.dx = r.d[0];
    in.dy = r.d[1];
    in.dz = r.d[2];
    in.rtmax = r.tmax;
    in.rayid = id;
    return in;
}

std::vector<inIntersectRay> CardRig::to_card_rays(const std::vector<TestRay> &rays)
{
    std::vector<inIntersectRay> out(rays.size());
    for (size_t i = 0; i < rays.size(); ++i)
        out[i] = card_ray(rays[i], uint32_t(i));
    return out;
}

static std::vector<fpg_block> as_blocks(const std::vector<inIntersectRay> &rays)
{
    std::vector<fpg_block> in(rays.size() * 2);
    std::memcpy(in.data(), rays.data(), rays.size() * sizeof(inIntersectRay));
    return in;
}

std::vector<outIntersectRay> CardRig::kdint(const std::vector<inIntersectRay> &rays, uint32_t arg,
                                            uint32_t opcode)
{
    std::vector<outIntersectRay> res(rays.size());
    const size_t max_units = FPG_CMD_MAX_UNITS;
    for (size_t at = 0; at < rays.size(); at += max_units) {
        size_t n = std::min(max_units, rays.size() - at);
        std::vector<inIntersectRay> part(rays.begin() + long(at), rays.begin() + long(at + n));
        auto out = transfer(opcode, uint32_t(n), arg, as_blocks(part), 2, 1);
        std::memcpy(&res[at], out.data(), n * sizeof(outIntersectRay));
    }
    return res;
}

std::vector<fpg_hit_bary> CardRig::kdintb(const std::vector<inIntersectRay> &rays, uint32_t arg)
{
    std::vector<fpg_hit_bary> res(rays.size());
    auto out = transfer(FPG_OP_KDINTB, uint32_t(rays.size()), arg, as_blocks(rays), 2, 2);
    std::memcpy(res.data(), out.data(), rays.size() * sizeof(fpg_hit_bary));
    return res;
}

}  // namespace fpgtest
