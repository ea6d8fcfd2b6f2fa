// SPDX-License-Identifier: MIT
// Expected timing registers for the QEMU device's qtest of design=
// (emulator/qemu/fpgray-test.c, /fpgray/timing/registers): the qtest data's
// scene and rays (fpgray-qtest-data) run through the in-process card model
// with the same design and the same three transfers the qtest makes (LOAD,
// CHGSCN, KdINT, each in periods per include/fpgray/schedule.h with zero
// padding). The device must show exactly these words: it is the same card
// behind a PCI adapter, and the cycle model depends only on the command
// stream (docs/timing.md), not on how the DMA engine splits it.
//
// usage: fpgray-qtest-timing DATA.bin DESIGN OUT.bin
// layout: u32 magic 'FQTT', u32 words (FPG_REG_TM_BASE..TM_LAST), u32 picks;
//         words x u32 after the KdINT batch, read in word order;
//         picks x {u32 ray, 8 x u32 FPG_REG_TM_RAY_OPS after selecting it};
//         words x u32 after a reset command.
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

#include "fpgray/hw.h"
#include "fpgray/schedule.h"
#include "fpgray_card.h"

namespace {

void transfer(fpg_card *card, uint32_t op, uint32_t units, uint32_t arg, const uint8_t *data,
              uint32_t rd, uint32_t wr, uint32_t offset)
{
    fpg_sched s;
    const uint32_t cmd = FPG_CMD(op, units);
    if (fpg_sched_init(&s, cmd, rd, wr, offset,
                       fpg_card_read_register(card, FPG_REG_OUTBUF_SIZE)) != FPG_SCHED_OK)
        throw std::runtime_error("the schedule refuses the transfer");
    std::vector<fpg_block> stream(size_t(s.rd_periods) * FPG_DMA_PERIOD_BLOCKS);
    std::memset(stream.data(), 0, stream.size() * sizeof(fpg_block));
    stream[0].w[0] = cmd;
    stream[0].w[1] = arg;
    if (s.in_blocks > 1)
        std::memcpy(&stream[1], data, (s.in_blocks - 1) * sizeof(fpg_block));
    std::vector<fpg_block> period(FPG_DMA_PERIOD_BLOCKS);
    fpg_sched_iter it{};
    fpg_period pr{}, pw{};
    while (fpg_sched_next(&s, &it, &pr, &pw)) {
        if (pr.active &&
            fpg_card_write(card, &stream[pr.first_block], FPG_DMA_PERIOD_BLOCKS) !=
                FPG_DMA_PERIOD_BLOCKS)
            throw std::runtime_error("the card refused input");
        if (pw.active &&
            fpg_card_read(card, period.data(), FPG_DMA_PERIOD_BLOCKS) != FPG_DMA_PERIOD_BLOCKS)
            throw std::runtime_error("short read from the card");
    }
}

std::vector<uint32_t> timing_words(fpg_card *card)
{
    std::vector<uint32_t> w;
    for (uint32_t r = FPG_REG_TM_BASE; r <= FPG_REG_TM_LAST; ++r)
        w.push_back(fpg_card_read_register(card, r));
    return w;
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc != 4) {
        std::fprintf(stderr, "usage: fpgray-qtest-timing DATA.bin DESIGN OUT.bin\n");
        return 2;
    }
    try {
        std::ifstream in(argv[1], std::ios::binary);
        std::vector<uint8_t> file((std::istreambuf_iterator<char>(in)),
                                  std::istreambuf_iterator<char>());
        uint32_t hdr[4];
        if (file.size() < 16 + sizeof(fpg_chgscn))
            throw std::runtime_error(std::string(argv[1]) + ": not qtest data");
        std::memcpy(hdr, file.data(), 16);
        const uint32_t lines = hdr[1], nrays = hdr[2], first_line = hdr[3];
        if (hdr[0] != 0x44545146u ||
            file.size() < 16 + sizeof(fpg_chgscn) + size_t(lines) * 16 + size_t(nrays) * 32)
            throw std::runtime_error(std::string(argv[1]) + ": not qtest data");
        const uint8_t *p = file.data() + 16;
        const uint8_t *scn = p;
        p += sizeof(fpg_chgscn);

        fpg_card_config cfg;
        fpg_card_config_default(&cfg);  // the device's defaults: ram-mib=256, outbuf
        if (std::strlen(argv[2]) >= sizeof(cfg.design))
            throw std::runtime_error("design spec too long");
        std::strcpy(cfg.design, argv[2]);
        fpg_card *card = fpg_card_new(&cfg, 0);
        if (!card)
            throw std::runtime_error(std::string("the card refuses design ") + argv[2]);

        // the qtest's LOAD: one unit of the first line - 1, then the lines
        std::vector<uint8_t> load((size_t(lines) + 1) * 16, 0);
        const uint32_t at = first_line - 1;
        std::memcpy(load.data(), &at, 4);
        std::memcpy(load.data() + 16, p, size_t(lines) * 16);
        p += size_t(lines) * 16;
        transfer(card, FPG_OP_LOAD, lines + 1, 0, load.data(), 1, 0, 0);
        transfer(card, FPG_OP_CHGSCN, 1, 0, scn, 4, 0, 0);
        transfer(card, FPG_OP_KDINT, nrays, 0, p, 2, 1, 1);

        std::vector<uint32_t> out = {0x54545146u, FPG_REG_TM_LAST - FPG_REG_TM_BASE + 1, 4};
        for (uint32_t v : timing_words(card))
            out.push_back(v);
        for (uint32_t ray : {0u, nrays / 2, nrays - 1, nrays}) {
            fpg_card_mmio_write(card, FPG_REG_OFFSET(FPG_REG_TM_RAY_SELECT), ray);
            out.push_back(ray);
            for (uint32_t k = 0; k < 8; ++k)
                out.push_back(fpg_card_read_register(card, FPG_REG_TM_RAY_OPS + k));
        }
        fpg_card_mmio_write(card, FPG_RST_RESET, FPG_RESET_KEY);
        fpg_card_mmio_read(card, FPG_RST_RESET);  // the acknowledge
        for (uint32_t v : timing_words(card))
            out.push_back(v);
        fpg_card_free(card);

        std::ofstream f(argv[3], std::ios::binary);
        f.write(reinterpret_cast<const char *>(out.data()), std::streamsize(out.size() * 4));
        if (!f)
            throw std::runtime_error(std::string("cannot write ") + argv[3]);
        std::printf("%s: design %s, %u rays, %u cycles\n", argv[3], argv[2], nrays,
                    out[3 + FPG_REG_TM_LAST_CYCLES - FPG_REG_TM_BASE]);
        return 0;
    } catch (const std::exception &e) {
        std::fprintf(stderr, "fpgray-qtest-timing: %s\n", e.what());
        return 1;
    }
}
