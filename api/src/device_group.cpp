// SPDX-License-Identifier: MIT
// A device group's work: a scene onto every card at once, a call's rays
// split across the cards in chunks they take as they finish, and a failed
// card's rays traced again on the others, its error reported.
#include <algorithm>
#include <atomic>
#include <cstdio>
#include <cstring>
#include <exception>
#include <mutex>
#include <string>
#include <vector>

#include "device_ops.hpp"
#include "group_chunks.hpp"

namespace fpgray {
namespace detail {

// Which card of a group an error came from, in its message.
std::string card_label(const DeviceState &d, size_t k)
{
    return "card " + std::to_string(k) + " of " + std::to_string(d.cards.size()) + " (" +
           d.cards[k]->name + ")";
}

namespace {

// An Error's own words, without the "fpgray: " and the errno, bits and
// code that its constructor adds around them (they are added again).
std::string own_words(const Error &x)
{
    std::string w = x.what();
    if (w.rfind("fpgray: ", 0) == 0)
        w.erase(0, 8);
    std::string tail;
    if (x.sys_errno())
        tail += std::string(": ") + std::strerror(x.sys_errno()) + " (errno " +
                std::to_string(x.sys_errno()) + ")";
    if (x.device_bits()) {
        char bits[48];
        std::snprintf(bits, sizeof(bits), " [card error bits 0x%x]", x.device_bits());
        tail += bits;
    }
    tail += std::string(" (") + to_string(x.code()) + ")";
    if (w.size() >= tail.size() && w.compare(w.size() - tail.size(), tail.size(), tail) == 0)
        w.resize(w.size() - tail.size());
    return w;
}

[[noreturn]] void rethrow_from_card(const DeviceState &d, size_t k, std::exception_ptr e,
                                    const std::string &tail = "")
{
    try {
        std::rethrow_exception(e);
    } catch (const Error &x) {
        throw Error(x.code(), card_label(d, k) + ": " + own_words(x) + tail, x.sys_errno(),
                    x.device_bits());
    } catch (const std::exception &x) {
        throw Error(ErrorCode::System, card_label(d, k) + ": " + x.what() + tail);
    }
}

// A group splits a call: smaller calls go whole to one card (round robin,
// no helper thread woken); larger ones are cut into chunks that the cards
// take as they finish (a busy or slower card takes fewer), each chunk
// written in place so results stay in order.
constexpr size_t kGroupMinChunk = 1024;

// A group with a card behind the driver takes the kernel rule.
const ChunkRule &chunk_rule(const DeviceState &d)
{
    for (const auto &c : d.cards)
        if (!c->in_process)
            return kKernelChunks;
    return kInProcessChunks;
}

// The next chunk of a call of n rays when `left` are not yet taken
// (group_chunks.hpp).
size_t chunk_rays(const DeviceState &d, size_t n, size_t left, size_t limit)
{
    return group_chunk_rays(chunk_rule(d), d.cards.size(), n, left, limit);
}

// Claim the next chunk of [0, n) from `next`; false when none is left.
bool claim_chunk(const DeviceState &d, std::atomic<size_t> &next, size_t n, size_t limit,
                 size_t *at, size_t *m)
{
    size_t cur = next.load(std::memory_order_relaxed);
    for (;;) {
        if (cur >= n)
            return false;
        const size_t take = chunk_rays(d, n, n - cur, limit);
        if (next.compare_exchange_weak(cur, cur + take, std::memory_order_relaxed)) {
            *at = cur;
            *m = take;
            return true;
        }
    }
}

struct CardFailure {
    size_t card, at, n;
    std::exception_ptr error;
};

// Rays [0, n) on the Device's card or cards. When a card of a group fails,
// the other cards go on with the rest, the rays of its failed chunk are
// traced again on a card that did not fail, and the call then throws the
// card's error (naming it): every result is written, nothing is lost, and
// the caller learns that a card needs attention (a lost scene, a timeout).
}  // namespace

void run_on_device(DeviceState &d, const SceneState &st, const Ray *rays, size_t n,
                   bool occlusion, Hit *hits, uint8_t *occ, size_t limit)
{
    if (d.cards.size() == 1) {
        run_rays(*d.card, st, rays, n, occlusion, hits, occ, limit);
        return;
    }
    const size_t cards = d.cards.size();
    auto run_part = [&](size_t k, size_t at, size_t m) {
        run_rays(*d.cards[k], *st.parts[k], rays + at, m, occlusion, hits ? hits + at : nullptr,
                 occ ? occ + at : nullptr, limit);
    };
    std::vector<CardFailure> failures;
    if (n <= kGroupMinChunk) {
        // the card this thread used last (its scene copy is warm in this
        // core's caches), else round robin; past a card that another
        // thread's call holds: renderer threads tracing one ray each (the
        // thesis' usage) then run side by side, each on a card of its own
        thread_local const DeviceState *last_group = nullptr;
        thread_local size_t last_card = 0;
        const size_t start = last_group == &d
                                 ? last_card % cards
                                 : d.next_small.fetch_add(1, std::memory_order_relaxed) % cards;
        size_t k = start;  // every card busy: wait on this one
        for (size_t i = 0; i < cards; ++i)
            if (d.cards[(start + i) % cards]->group_calls.load() == 0) {
                k = (start + i) % cards;
                break;
            }
        last_group = &d;
        last_card = k;
        // two threads that see one card idle at the same moment both take
        // it and take turns on it: rare, and it costs time, not answers
        struct Busy {
            std::atomic<unsigned> &calls;
            explicit Busy(std::atomic<unsigned> &c) : calls(c) { calls.fetch_add(1); }
            ~Busy() { calls.fetch_sub(1); }
        } busy{d.cards[k]->group_calls};
        try {
            run_part(k, 0, n);
            return;
        } catch (...) {
            failures.push_back({k, 0, n, std::current_exception()});
        }
    } else {
        std::atomic<size_t> next{0};
        std::mutex fail_lock;
        d.group->run_all([&](size_t k) {
            size_t at, m;
            while (claim_chunk(d, next, n, limit, &at, &m)) {
                try {
                    run_part(k, at, m);
                } catch (...) {
                    std::lock_guard<std::mutex> l(fail_lock);
                    failures.push_back({k, at, m, std::current_exception()});
                    return;  // a failed card takes no more rays in this call
                }
            }
        });
    }
    if (failures.empty())
        return;
    std::sort(failures.begin(), failures.end(),
              [](const CardFailure &a, const CardFailure &b) { return a.at < b.at; });
    std::vector<bool> failed(cards, false);
    for (const CardFailure &f : failures)
        failed[f.card] = true;
    size_t lost = 0;
    for (const CardFailure &f : failures) {
        bool done = false;
        for (size_t k = 0; k < cards && !done; ++k) {
            if (failed[k])
                continue;
            try {
                run_part(k, f.at, f.n);
                done = true;
            } catch (...) {
                failed[k] = true;  // and on to the next healthy card
            }
        }
        if (!done)
            lost += f.n;
    }
    const CardFailure &first = failures[0];
    const std::string range =
        "rays " + std::to_string(first.at) + " .. " + std::to_string(first.at + first.n - 1);
    rethrow_from_card(
        d, first.card, first.error,
        lost ? "; " + std::to_string(lost) + " rays are not answered (no card of the group could)"
             : " (" + range + "); " + std::string(failures.size() > 1 ? "those cards' rays" : "its rays") +
                   " were traced again on the other cards: every result is written");
}

std::shared_ptr<SceneState> upload_to_group(DeviceState &d, const CompiledScene &cs)
{
    // a group: the scene goes to every card, all at once; if one card
    // refuses, the scene is released from the others again (by the parts'
    // destructors) and the call throws that card's error
    std::vector<std::shared_ptr<SceneState>> parts(d.cards.size());
    std::vector<std::exception_ptr> failed(d.cards.size());
    d.group->run_all([&](size_t k) {
        try {
            parts[k] = upload_retrying(d.cards[k], cs);
        } catch (...) {
            failed[k] = std::current_exception();
        }
    });
    for (size_t k = 0; k < failed.size(); ++k)
        if (failed[k])
            rethrow_from_card(d, k, failed[k]);
    auto st = std::make_shared<SceneState>();
    st->stats = cs.stats();
    st->triangles = cs.triangle_count();
    st->parts = std::move(parts);
    return st;
}

}  // namespace detail
}  // namespace fpgray
