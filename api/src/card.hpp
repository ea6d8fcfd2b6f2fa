// SPDX-License-Identifier: MIT
// One card as the library sees it: its backend, its scene slots and RAM
// allocator, and the generation that tells live scenes from lost ones.
// Every Device and every FPGRay of a process that names the same card
// shares one Card (card resources belong to the card, not to a handle).
#ifndef FPGRAY_CARD_HPP
#define FPGRAY_CARD_HPP

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "backend.hpp"
#include "line_allocator.hpp"

namespace fpgray {

struct Card {
    enum class Slot : uint8_t { Free, Scene, Thesis };

    std::string name;
    std::unique_ptr<Backend> backend;
    bool in_process = false;  // the card model in this process (an "emu" name)
    uint32_t functions = 0;
    uint32_t outbuf_blocks = 0;
    // Rays per transfer that the output buffer can hold with the offset
    // below, for results of 1 and 2 blocks (KdINT/KdOCC, KdINTB).
    uint32_t max_rays[3] = {0, 0, 0};
    uint16_t ray_offset[3] = {1, 1, 1};

    // Lock order: book_lock, then transfer_lock.
    std::mutex book_lock;      // slots, ram, table_generation
    std::mutex transfer_lock;  // one transfer at a time; resets_seen
    // Bumped whenever the card lost its scenes (any reset, seen or done).
    // Written under transfer_lock; read anywhere.
    std::atomic<uint64_t> generation{0};
    // A device group's whole-call rays running on this card now: a group
    // sends a small call to an idle card (device_group.cpp).
    std::atomic<unsigned> group_calls{0};

    // Under book_lock; valid for generation table_generation only.
    Slot slots[FPG_SCENE_SLOTS] = {};
    LineAllocator ram;
    uint64_t table_generation = 0;
    // What the thesis API claimed from the card's owner (the driver) for
    // the slots and lines it addresses itself; given back when the card
    // loses its scenes (sync_table) or is closed.
    struct Claim {
        uint32_t slot;  // Backend::kNoSlot for lines
        uint64_t first, lines;
    };
    std::vector<Claim> thesis_claims;
    // The slot the thesis API's last CHGSCN configured: its KdINT rays go
    // there by their dedicated scene id (thesis_api.cpp), not by the card's
    // current slot, which any other user's CHGSCN moves. 0 after a reset.
    uint32_t thesis_slot = 0;

    // Under transfer_lock.
    uint32_t resets_seen = 0;
    uint32_t last_reset_answer = 0;

    // Runs one transfer under transfer_lock. With scene_generation, first
    // refuses if that generation is gone, and refuses the results if the
    // card was reset meanwhile (Error SceneLost). A failed transfer leaves
    // the card idle: the backend drains or resets it, and a reset is
    // noticed here and loses every scene.
    void transfer(const Transfer &t, const uint64_t *scene_generation = nullptr);
    // Reset the card (under both locks); returns the resetter's answer.
    uint32_t reset();
    // Under book_lock: forget the slots and RAM of a lost generation.
    void sync_table();

private:
    bool notice_resets();  // under transfer_lock
    bool notice_resets(uint32_t resets_now);
};

// The process' Card for a device name ("emu...", a device path), opened on
// first use. In-process cards live as long as the process, as a card in the
// machine does; a driver's card is closed with its last user.
std::shared_ptr<Card> open_card(const std::string &name);

[[noreturn]] void throw_scene_lost(const std::string &why);

}  // namespace fpgray

#endif
