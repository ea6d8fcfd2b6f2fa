// SPDX-License-Identifier: MIT
// Drives a card model the way the driver and the in-process backend do:
// every transfer goes through the shared period schedule (schedule.h), with
// zero padding in and cropping out.
#ifndef FPGRAY_TEST_CARD_RIG_HPP
#define FPGRAY_TEST_CARD_RIG_HPP

#include <cstdint>
#include <vector>

#include "brute_force.hpp"
#include "fpgray/hw.h"
#include "fpgray_card.h"
#include "median_tree.hpp"

namespace fpgtest {

fpg_card_config default_config();

// One test ray as the card's KdINT input block, with ray id `id`.
inIntersectRay card_ray(const TestRay &r, uint32_t id);

class CardRig {
public:
    explicit CardRig(const fpg_card_config &cfg = default_config());
    ~CardRig();
    CardRig(const CardRig &) = delete;
    CardRig &operator=(const CardRig &) = delete;

    fpg_card *card() const { return card_; }
    uint32_t reg(uint32_t word) { return fpg_card_read_register(card_, word); }
    void mmio_clear_errors()
    {
        fpg_card_mmio_write(card_, FPG_REG_OFFSET(FPG_REG_ERROR), FPG_ERR_ALL);
    }

    // One scheduled transfer: command block, then units * rd blocks of
    // `in`; returns units * wr result blocks. Fails the test on a short read.
    std::vector<fpg_block> transfer(uint32_t opcode, uint32_t units, uint32_t arg,
                                    const std::vector<fpg_block> &in, uint32_t rd, uint32_t wr,
                                    uint32_t offset = 1);

    void load(uint32_t first_line, const std::vector<fpg_block> &lines);
    std::vector<fpg_block> store(uint32_t line, uint32_t n);
    void chgscn(const std::vector<fpg_chgscn> &units);
    void load_image(const CardImage &img, uint32_t slot = 0);

    std::vector<inIntersectRay> to_card_rays(const std::vector<TestRay> &rays);
    std::vector<outIntersectRay> kdint(const std::vector<inIntersectRay> &rays, uint32_t arg = 0,
                                       uint32_t opcode = FPG_OP_KDINT);
    std::vector<fpg_hit_bary> kdintb(const std::vector<inIntersectRay> &rays, uint32_t arg = 0);

private:
    fpg_card *card_;
};

}  // namespace fpgtest

#endif
