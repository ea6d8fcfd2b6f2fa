// SPDX-License-Identifier: MIT
#include "card_group.hpp"

#include <glob.h>

#include <algorithm>
#include <cstdlib>
#include <set>

#include "fpgray/error.hpp"

namespace fpgray {

namespace {

// /dev/fpgray0, /dev/fpgray1, ... in minor order (fpgray10 after fpgray9)
std::vector<std::string> every_driver_card()
{
    std::vector<std::pair<long, std::string>> found;
    glob_t g{};
    if (::glob("/dev/fpgray[0-9]*", 0, nullptr, &g) == 0) {
        for (size_t i = 0; i < g.gl_pathc; ++i) {
            const std::string p = g.gl_pathv[i];
            char *end = nullptr;
            const long minor = std::strtol(p.c_str() + 11, &end, 10);
            if (end && !*end)
                found.emplace_back(minor, p);
        }
    }
    ::globfree(&g);
    std::sort(found.begin(), found.end());
    std::vector<std::string> out;
    for (auto &f : found)
        out.push_back(f.second);
    return out;
}

}  // namespace

std::vector<std::string> group_members(const std::string &name)
{
    if (name == "all") {
        auto all = every_driver_card();
        if (all.empty())
            throw Error(ErrorCode::NoDevice,
                        "device \"all\": no /dev/fpgrayN (is fpgray.ko loaded and a card "
                        "present?); in-process cards are grouped by name, e.g. "
                        "\"emu:card=0+emu:card=1\"");
        return all;
    }
    if (name.find('+') == std::string::npos)
        return {name};
    std::vector<std::string> out;
    std::set<std::string> seen;
    size_t at = 0;
    for (;;) {
        const size_t plus = name.find('+', at);
        const std::string m = name.substr(at, plus == std::string::npos ? plus : plus - at);
        if (m.empty() || m == "all")
            throw Error(ErrorCode::NoDevice, "device group '" + name +
                                                 "': every member names one card (\"emu...\" "
                                                 "or a device path)");
        if (!seen.insert(m).second)
            throw Error(ErrorCode::NoDevice, "device group '" + name + "' names '" + m +
                                                 "' twice (emu:card=N makes distinct "
                                                 "in-process cards)");
        out.push_back(m);
        if (plus == std::string::npos)
            return out;
        at = plus + 1;
    }
}

GroupRunner::~GroupRunner()
{
    {
        std::lock_guard<std::mutex> l(lock_);
        stopping_ = true;
    }
    start_cv_.notify_all();
    for (auto &t : threads_)
        t.join();
}

void GroupRunner::run_all(const std::function<void(size_t)> &fn)
{
    std::lock_guard<std::mutex> call(call_lock_);
    {
        std::lock_guard<std::mutex> l(lock_);
        while (threads_.size() + 1 < cards_)
            threads_.emplace_back([this, k = threads_.size() + 1] { helper(k); });
        fn_ = &fn;
        pending_ = cards_ - 1;
        ++epoch_;
    }
    start_cv_.notify_all();
    fn(0);
    std::unique_lock<std::mutex> l(lock_);
    done_cv_.wait(l, [this] { return pending_ == 0; });
    fn_ = nullptr;
}

void GroupRunner::helper(size_t k)
{
    uint64_t seen = 0;
    std::unique_lock<std::mutex> l(lock_);
    for (;;) {
        start_cv_.wait(l, [&] { return stopping_ || epoch_ != seen; });
        if (stopping_)
            return;
        seen = epoch_;
        const std::function<void(size_t)> *fn = fn_;
        l.unlock();
        (*fn)(k);
        l.lock();
        if (--pending_ == 0)
            done_cv_.notify_one();
    }
}

}  // namespace fpgray
