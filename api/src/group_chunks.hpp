// SPDX-License-Identifier: MIT
// How a device group cuts a call into chunks (device_group.cpp; docs/api.md,
// "Several cards"). Here on its own so that the tests can check the split.
#ifndef FPGRAY_GROUP_CHUNKS_HPP
#define FPGRAY_GROUP_CHUNKS_HPP

#include <algorithm>
#include <cstddef>

namespace fpgray {
namespace detail {

// How large the chunks are, per backend (docs/api.md). A transfer has a
// fixed cost beside its rays: on the in-process card a call and a wake-up
// of its worker (microseconds); through fpgray.ko an ioctl, pinning,
// doorbells, interrupts and two wake-ups (tens of microseconds on a real
// card, most of a millisecond in a TCG guest, where 1024 rays took about
// as long to send as to trace). A chunk must be long against that cost,
// and each card must get several so that the cards finish together.
struct ChunkRule {
    size_t min_rays;  // about the shortest chunk (the floor, below)
    size_t per_card;  // chunks per card when the call is long enough
};
constexpr ChunkRule kInProcessChunks{1024, 8};
constexpr ChunkRule kKernelChunks{16384, 4};

// The next chunk of a call of n rays over `cards` cards when `left` are
// not yet taken: left / (cards x per_card) rays (guided self-scheduling:
// the first chunk is n / (cards x per_card), later ones shrink with what is
// left, so the cards finish within one short chunk of each other instead
// of one long one), but at least the call's floor; at most the batch limit
// and what is left. The floor is about min_rays, cut so that the call
// splits into a multiple of `cards` chunks of it: n / (cards x q) with q =
// n / (cards x min_rays), both rounded up. A call of a few minimum chunks
// then goes in equal shares (2 cards, 48,077 rays through the driver: 4
// chunks of 12,020, where chunks of 16,384 made 3, two on one card: 1.5x
// one card at best), and a call shorter than cards x min_rays is split
// evenly, one chunk per card.
inline size_t group_chunk_rays(const ChunkRule &r, size_t cards, size_t n, size_t left,
                               size_t limit)
{
    const size_t q = (n + cards * r.min_rays - 1) / (cards * r.min_rays);
    const size_t floor = (n + cards * q - 1) / (cards * q);
    const size_t chunk = std::max(left / (cards * r.per_card), floor);
    return std::max<size_t>(1, std::min({limit, chunk, left}));
}

}  // namespace detail
}  // namespace fpgray

#endif
