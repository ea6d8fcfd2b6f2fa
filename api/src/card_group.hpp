// SPDX-License-Identifier: MIT
// A device group: one Device over several cards. The names a group is
// written with ("all", "a+b+..."), and the helper threads that drive the
// group's cards at once, one thread per card, the caller's own thread
// driving the first.
#ifndef FPGRAY_CARD_GROUP_HPP
#define FPGRAY_CARD_GROUP_HPP

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace fpgray {

// The cards a device name stands for: "all" is every /dev/fpgrayN there is
// (in minor order), "a+b+..." the cards named (each as Device(name) takes
// it), anything else the one card it names. Throws Error(NoDevice) for
// "all" without a card and for an empty or repeated member.
std::vector<std::string> group_members(const std::string &name);

// Runs fn(k) for every card k of a group of n at once: k = 0 in the calling
// thread, the others on helper threads started on the first call and kept.
// One call at a time (callers from several threads take turns). fn must
// not throw.
class GroupRunner {
public:
    explicit GroupRunner(size_t cards) : cards_(cards) {}
    ~GroupRunner();
    GroupRunner(const GroupRunner &) = delete;
    GroupRunner &operator=(const GroupRunner &) = delete;

    size_t cards() const { return cards_; }
    void run_all(const std::function<void(size_t)> &fn);

private:
    void helper(size_t k);

    const size_t cards_;
    std::mutex call_lock_;  // one run_all at a time
    std::mutex lock_;       // everything below
    std::condition_variable start_cv_, done_cv_;
    const std::function<void(size_t)> *fn_ = nullptr;
    uint64_t epoch_ = 0;    // bumped per call: helpers run once per epoch
    size_t pending_ = 0;    // helpers still running the current call
    bool stopping_ = false;
    std::vector<std::thread> threads_;
};

}  // namespace fpgray

#endif
