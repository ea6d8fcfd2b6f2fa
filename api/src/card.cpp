// SPDX-License-Identifier: MIT
#include "card.hpp"

#include <sys/stat.h>

#include <climits>
#include <cstdlib>
#include <map>
#include <vector>

#include "fpgray/schedule.h"

namespace fpgray {

[[noreturn]] void throw_scene_lost(const std::string &why)
{
    throw Error(ErrorCode::SceneLost, why + ": upload the scene again");
}

bool Card::notice_resets() { return notice_resets(backend->read_register(FPG_REG_RESETS)); }

bool Card::notice_resets(uint32_t r)
{
    if (r == resets_seen)
        return false;
    resets_seen = r;
    generation.fetch_add(1);
    return true;
}

void Card::transfer(const Transfer &t, const uint64_t *scene_generation)
{
    std::lock_guard<std::mutex> xfer(transfer_lock);
    if (scene_generation && *scene_generation != generation.load())
        throw_scene_lost("the scene was lost by a reset of the card");
    try {
        backend->transfer(t);
    } catch (...) {
        notice_resets();  // the backend's recovery, or the driver's, may have reset it
        throw;
    }
    // a reset between or during transfers (the driver after another
    // process' timeout, the watchdog) empties every slot: results of this
    // transfer answered an empty slot, so they are refused
    if (notice_resets(backend->resets_after_transfer()) && scene_generation)
        throw_scene_lost("the card was reset (by the driver, its watchdog or another user)");
}

uint32_t Card::reset()
{
    std::lock_guard<std::mutex> book(book_lock);
    std::lock_guard<std::mutex> xfer(transfer_lock);
    try {
        last_reset_answer = backend->reset();
    } catch (...) {
        notice_resets();
        throw;
    }
    resets_seen = backend->read_register(FPG_REG_RESETS);
    generation.fetch_add(1);
    sync_table();
    return last_reset_answer;
}

void Card::sync_table()
{
    const uint64_t g = generation.load();
    if (g == table_generation)
        return;
    for (auto &s : slots)
        s = Slot::Free;
    ram.init(ram.total());
    // the thesis' scene is gone with the others: its claims go back
    for (const Claim &k : thesis_claims)
        backend->unclaim(k.slot, k.first, k.lines);
    thesis_claims.clear();
    thesis_slot = 0;  // a reset makes slot 0 the card's current one
    table_generation = g;
}

namespace {

// Rays per transfer that fit the card's output buffer: the largest count up
// to the default batch whose schedule the card can hold (offset 1, else 0).
void fit_batches(Card &c)
{
    constexpr uint32_t kDefaultBatch = 1u << 18;
    for (uint32_t w = 1; w <= 2; ++w) {
        for (uint16_t off : {uint16_t(1), uint16_t(0)}) {
            auto fits = [&](uint32_t m) {
                fpg_sched s;
                return fpg_sched_init(&s, FPG_CMD(FPG_OP_KDINT, m), FPG_KDINT_IN, w, off,
                                      c.outbuf_blocks) == FPG_SCHED_OK;
            };
            if (!fits(1))
                continue;
            uint32_t lo = 1, hi = kDefaultBatch;  // fits(lo), find the largest
            if (fits(hi)) {
                lo = hi;
            } else {
                while (hi - lo > 1) {
                    const uint32_t mid = lo + (hi - lo) / 2;
                    (fits(mid) ? lo : hi) = mid;
                }
            }
            if (lo > c.max_rays[w]) {
                c.max_rays[w] = lo;
                c.ray_offset[w] = off;
            }
        }
        if (!c.max_rays[w])
            throw Error(ErrorCode::NoDevice, c.name + ": the card's output buffer of " +
                                                 std::to_string(c.outbuf_blocks) +
                                                 " blocks cannot hold one ray's results");
    }
}

std::shared_ptr<Card> make_card(const std::string &name)
{
    auto c = std::make_shared<Card>();
    c->name = name;
    c->in_process = name == "emu" || name.rfind("emu:", 0) == 0;
    if (c->in_process)
        c->backend = make_emu_backend(name);
    else if (name.find('/') != std::string::npos)
        c->backend = make_kernel_backend(name);
    else
        throw Error(ErrorCode::NoDevice, "unknown device '" + name +
                                             "': use \"emu\" or a path such as /dev/fpgray0");
    const DeviceInfo in = c->backend->info();
    c->functions = in.functions;
    c->outbuf_blocks = in.outbuf_blocks;
    c->ram.init(in.ram_lines);
    c->resets_seen = in.resets;
    fit_batches(*c);
    return c;
}

// One key per card: "emu" and "emu:" are the same card; a device path is
// its canonical path.
std::string card_key(const std::string &name)
{
    if (name == "emu:")
        return "emu";
    if (name.find('/') != std::string::npos) {
        char buf[PATH_MAX];
        if (::realpath(name.c_str(), buf))
            return buf;
    }
    return name;
}

}  // namespace

std::shared_ptr<Card> open_card(const std::string &name)
{
    static std::mutex lock;
    static std::map<std::string, std::weak_ptr<Card>> open;
    static std::vector<std::shared_ptr<Card>> in_process;  // kept for the process' life
    const std::string key = card_key(name);
    std::lock_guard<std::mutex> l(lock);
    if (auto c = open[key].lock())
        return c;
    auto c = make_card(key == "emu" ? "emu" : name);
    open[key] = c;
    if (c->in_process)
        in_process.push_back(c);
    return c;
}

}  // namespace fpgray
