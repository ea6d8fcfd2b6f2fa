// SPDX-License-Identifier: MIT
// The Device's work under its public calls, shared by its files:
// device.cpp (Device, Scene, uploads to one card), ray_batches.cpp (rays on
// one card) and device_group.cpp (a device group's split and its errors).
#ifndef FPGRAY_DEVICE_OPS_HPP
#define FPGRAY_DEVICE_OPS_HPP

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "device_state.hpp"

namespace fpgray {
namespace detail {

// Time a transfer of units may take on a healthy card: the driver's default
// plus 10 us per unit (the thesis' card does about 1 us per ray).
inline uint32_t transfer_timeout_ms(size_t units) { return uint32_t(10000 + units / 100); }

// Rays [0, n) of one scene on one card, in batches of at most batch_limit
// rays: hits (intersect) or occ (occluded) written in order.
void run_rays(Card &card, const SceneState &st, const Ray *rays, size_t n, bool occlusion,
              Hit *hits, uint8_t *occ, size_t batch_limit);

// The same on the Device's card, or split across a group's cards.
void run_on_device(DeviceState &d, const SceneState &st, const Ray *rays, size_t n,
                   bool occlusion, Hit *hits, uint8_t *occ, size_t limit);

// A compiled scene onto one card (once more after a reset during it).
std::shared_ptr<SceneState> upload_retrying(const std::shared_ptr<Card> &card,
                                            const CompiledScene &cs);
// ... and onto every card of a group, all at once.
std::shared_ptr<SceneState> upload_to_group(DeviceState &d, const CompiledScene &cs);

// "card 1 of 2 (/dev/fpgray1)", for errors of a group.
std::string card_label(const DeviceState &d, size_t k);

}  // namespace detail
}  // namespace fpgray

#endif
