// SPDX-License-Identifier: MIT
// The card's thread pool (emulator/core/workers.c): every item of every job
// exactly once, the other threads taking part, and a job that does not wait
// for a worker the system does not run (the threads=2 anomaly of issue 12:
// the caller waited for every worker to wake up, even with nothing left).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <random>
#include <thread>
#include <vector>

extern "C" {
#include "workers.h"
}

namespace {

struct Pool {
    explicit Pool(unsigned threads) : p(fpg_pool_new(threads)) {}
    ~Pool() { fpg_pool_free(p); }
    fpg_pool *p;
};

struct Count {
    std::vector<std::atomic<unsigned>> hits;
    std::atomic<unsigned> bad_worker{0};
    unsigned threads;
    explicit Count(size_t n, unsigned t) : hits(n), threads(t) {}
};

void count_items(void *ctx, size_t begin, size_t end, unsigned worker)
{
    auto *c = static_cast<Count *>(ctx);
    if (worker >= c->threads || begin >= end)
        c->bad_worker++;
    for (size_t i = begin; i < end; ++i)
        c->hits[i]++;
}

TEST(Workers, EveryItemOfEveryJobExactlyOnce)
{
    std::mt19937 rng(7);
    for (unsigned threads : {1u, 2u, 3u, 5u}) {
        Pool pool(threads);
        ASSERT_NE(pool.p, nullptr);
        EXPECT_EQ(fpg_pool_threads(pool.p), threads);
        // many jobs back to back, so that late workers meet newer jobs
        for (int job = 0; job < 400; ++job) {
            const size_t n = std::uniform_int_distribution<size_t>(0, 3000)(rng);
            const size_t chunk = std::uniform_int_distribution<size_t>(0, 80)(rng);
            Count c(n, threads);
            fpg_pool_run(pool.p, n, chunk, count_items, &c);
            for (size_t i = 0; i < n; ++i)
                ASSERT_EQ(c.hits[i].load(), 1u)
                    << "item " << i << " of " << n << ", chunk " << chunk << ", threads " << threads;
            ASSERT_EQ(c.bad_worker.load(), 0u);
        }
    }
}

// The caller's first chunk waits until another thread has done one: the
// job is spread over the threads, not run by the caller alone.
struct Wait {
    std::atomic<unsigned> others{0};
    std::atomic<bool> timed_out{false};
};

void wait_for_others(void *ctx, size_t begin, size_t, unsigned worker)
{
    auto *w = static_cast<Wait *>(ctx);
    if (worker != 0) {
        w->others++;
        return;
    }
    if (begin != 0)
        return;
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!w->others.load() && std::chrono::steady_clock::now() < until)
        std::this_thread::sleep_for(std::chrono::microseconds(100));
    if (!w->others.load())
        w->timed_out = true;
}

TEST(Workers, OtherThreadsTakeChunksWhileTheCallerIsBusy)
{
    Pool pool(2);
    ASSERT_NE(pool.p, nullptr);
    Wait w;
    fpg_pool_run(pool.p, 64, 1, wait_for_others, &w);
    EXPECT_FALSE(w.timed_out.load());
    EXPECT_GT(w.others.load(), 0u);
}

// A worker that does not run (held: as a thread descheduled on a loaded
// machine) must not hold up a job that the caller can finish alone. The
// pool of the second and third sessions waited for every worker to check
// in, so this job waited as long as the worker was held.
TEST(Workers, AJobDoesNotWaitForAWorkerThatIsNotRunning)
{
    Pool pool(3);
    ASSERT_NE(pool.p, nullptr);
    fpg_pool_hold(pool.p, 1, 1);
    fpg_pool_hold(pool.p, 2, 1);
    const size_t n = 5000;
    Count c(n, 3);
    auto job = std::async(std::launch::async, [&] {
        for (int k = 0; k < 50; ++k) {
            for (auto &h : c.hits)
                h = 0;
            fpg_pool_run(pool.p, n, 64, count_items, &c);
        }
    });
    const bool finished = job.wait_for(std::chrono::seconds(20)) == std::future_status::ready;
    fpg_pool_hold(pool.p, 1, 0);  // let it go either way, so the test ends
    fpg_pool_hold(pool.p, 2, 0);
    job.wait();
    EXPECT_TRUE(finished) << "the jobs waited for the held workers";
    for (size_t i = 0; i < n; ++i)
        ASSERT_EQ(c.hits[i].load(), 1u) << "item " << i;
    // released, they work again
    Wait w;
    fpg_pool_run(pool.p, 64, 1, wait_for_others, &w);
    EXPECT_FALSE(w.timed_out.load());
}

}  // namespace
