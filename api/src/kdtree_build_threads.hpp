// SPDX-License-Identifier: MIT
// The k-d tree build's threads: the caller and T - 1 workers started for one
// build, a count of idle ones that every part of the build draws on, tasks
// handed to them, and a fork-join of a few parts of one job.
//
// A part of the build that can use another thread (an independent subtree,
// the right side of a sort, a range of a node's edges) takes one if one is
// idle, posts a task, goes on with its own part and then waits for the task.
// A thread that waits runs queued tasks meanwhile, so nothing waits for a
// thread that is busy elsewhere, and counts as idle while it waits. So the
// upper levels, where one node's sort and sweep would leave the other cores
// idle, and the end of a build, where one subtree finishes before another,
// use every thread, and the deep levels fork nothing. Only the speed depends
// on how the work falls on the threads: every part writes its own places, so
// the tree is the same whatever ran where.
//
// The workers spin while the build runs instead of sleeping: on a loaded
// machine a thread that is started or woken waits for the scheduler's next
// turn on another core, 1.5 ms on average on the 2-core machine of
// docs/performance.md section 4, longer than most of the tasks it would run.
// They exist only for the build, which keeps every core busy anyway.
#ifndef FPGRAY_KDTREE_BUILD_THREADS_HPP
#define FPGRAY_KDTREE_BUILD_THREADS_HPP

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <exception>
#include <mutex>
#include <system_error>
#include <thread>
#include <vector>

namespace fpgray {
namespace detail {

// One job handed to another thread: (*job)(part). The task and the job live
// in the poster's frame until the poster's wait() returns (nothing here
// allocates, so posting cannot fail).
struct BuildTask {
    template <typename Job>
    void set(Job &job, int part_no = 0)
    {
        fn = [](void *j, int p) { (*static_cast<Job *>(j))(p); };
        arg = &job;
        part = part_no;
    }

    void (*fn)(void *, int) = nullptr;
    void *arg = nullptr;
    int part = 0;
    bool gives_thread = true;  // gives the poster's taken thread back when done
    std::atomic<bool> done{false};
    std::exception_ptr error;  // what the job threw
};

class BuildThreads {
public:
    // threads >= 1: the caller and threads - 1 workers (fewer if the system
    // has no more threads to give; the build then just runs on fewer)
    explicit BuildThreads(unsigned threads)
    {
        for (unsigned i = 1; i < threads; ++i) {
            try {
                workers_.emplace_back([this] { work(); });
            } catch (const std::system_error &) {
                break;
            }
        }
        spare_.store(int(workers_.size()));
    }
    ~BuildThreads()
    {
        stop_.store(true);
        for (auto &w : workers_)
            w.join();
    }
    BuildThreads(const BuildThreads &) = delete;
    BuildThreads &operator=(const BuildThreads &) = delete;

    // One idle thread for the caller's use, if one is idle.
    bool take()
    {
        int n = spare_.load(std::memory_order_relaxed);
        while (n > 0)
            if (spare_.compare_exchange_weak(n, n - 1))
                return true;
        return false;
    }
    void give() { spare_.fetch_add(1); }
    int spare() const { return spare_.load(); }

    // Queue t for a worker (or a waiting thread). If t.gives_thread, the
    // caller has taken a thread for it, and t gives it back when done.
    void post(BuildTask &t)
    {
        std::lock_guard<std::mutex> g(mu_);
        queue_.push_back(&t);
        queued_.fetch_add(1);
    }

    // Returns once t is done, running queued tasks meanwhile; counts as an
    // idle thread meanwhile if idle_meanwhile. Rethrows what t threw.
    void wait(BuildTask &t, bool idle_meanwhile = true)
    {
        if (idle_meanwhile)
            give();
        unsigned spins = 0;
        while (!t.done.load(std::memory_order_acquire))
            if (run_one())
                spins = 0;
            else
                pause(spins);
        if (idle_meanwhile)
            spare_.fetch_sub(1);
        if (t.error)
            std::rethrow_exception(t.error);
    }

private:
    // Spins, and after kSpinsBeforeYield idle turns in a row also yields:
    // with more threads than free cores (another program's threads, a
    // 3-thread build on 2 cores) a worker that only spun would keep the
    // core from the thread that holds the work until its time slice ends.
    static constexpr unsigned kSpinsBeforeYield = 1024;
    static void pause(unsigned &spins)
    {
        if (spins < kSpinsBeforeYield) {
            ++spins;
#if defined(__x86_64__) || defined(__i386__)
            __builtin_ia32_pause();
#endif
        } else {
            std::this_thread::yield();
        }
    }

    // Runs the newest queued task, if there is one.
    bool run_one()
    {
        if (queued_.load(std::memory_order_acquire) == 0)
            return false;
        BuildTask *t = nullptr;
        {
            std::lock_guard<std::mutex> g(mu_);
            if (queue_.empty())
                return false;
            t = queue_.back();
            queue_.pop_back();
            queued_.fetch_sub(1);
        }
        try {
            t->fn(t->arg, t->part);
        } catch (...) {
            t->error = std::current_exception();
        }
        if (t->gives_thread)
            give();
        t->done.store(true, std::memory_order_release);
        return true;
    }

    void work()
    {
        unsigned spins = 0;
        while (!stop_.load(std::memory_order_relaxed))
            if (run_one())
                spins = 0;
            else
                pause(spins);
    }

    std::atomic<int> spare_{0};
    std::atomic<int> queued_{0};
    std::atomic<bool> stop_{false};
    std::mutex mu_;
    std::vector<BuildTask *> queue_;
    std::vector<std::thread> workers_;
};

// A few threads working on one job in parts: the caller and up to
// max_parts - 1 idle threads, held from construction to destruction, so that
// every phase of the job (say, counting, then writing where the counts say)
// is cut into the same parts. run(f) calls f(part, parts) for part = 0 ..
// parts() - 1, part 0 on the calling thread, the others as tasks, and
// returns when all have returned. f must not throw; the parts must write
// disjoint places.
class ThreadTeam {
public:
    static constexpr int kMaxParts = 8;

    ThreadTeam(BuildThreads &threads, int max_parts) : threads_(threads)
    {
        max_parts = std::min(max_parts, kMaxParts);
        while (parts_ < max_parts && threads_.take())
            ++parts_;
    }
    ~ThreadTeam()
    {
        for (int p = 1; p < parts_; ++p)
            threads_.give();
    }
    ThreadTeam(const ThreadTeam &) = delete;
    ThreadTeam &operator=(const ThreadTeam &) = delete;

    int parts() const { return parts_; }

    template <typename F>
    void run(F &&f)
    {
        BuildTask tasks[kMaxParts];
        auto job = [&f, this](int p) { f(p, parts_); };
        for (int p = 1; p < parts_; ++p) {
            tasks[p].set(job, p);
            tasks[p].gives_thread = false;  // the team gives its threads back
            threads_.post(tasks[p]);
        }
        f(0, parts_);
        for (int p = 1; p < parts_; ++p)
            threads_.wait(tasks[p], false);
    }

private:
    BuildThreads &threads_;
    int parts_ = 1;
};

// Where part p of n things cut into parts nearly equal parts begins (part
// p ends where p + 1 begins)
inline size_t part_begin(size_t n, int p, int parts) { return n * size_t(p) / size_t(parts); }

}  // namespace detail
}  // namespace fpgray

#endif
