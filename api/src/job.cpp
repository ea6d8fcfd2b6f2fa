// SPDX-License-Identifier: MIT
// fpgray::Job and the Device's job queue.
#include "device_state.hpp"

namespace fpgray {

Job::~Job()
{
    if (f_.valid())
        f_.wait();  // the job may still write into the caller's buffers
}

Job &Job::operator=(Job &&other) noexcept
{
    if (this != &other) {
        if (f_.valid())
            f_.wait();
        f_ = std::move(other.f_);
    }
    return *this;
}

void Job::wait() const
{
    if (!f_.valid())
        throw Error(ErrorCode::InvalidArgument, "wait on an empty Job");
    f_.wait();
}

std::future_status Job::wait_for(std::chrono::milliseconds d) const
{
    if (!f_.valid())
        throw Error(ErrorCode::InvalidArgument, "wait_for on an empty Job");
    return f_.wait_for(d);
}

void Job::get()
{
    if (!f_.valid())
        throw Error(ErrorCode::InvalidArgument, "get on an empty Job");
    f_.get();
}

namespace detail {

DeviceState::~DeviceState()
{
    {
        std::lock_guard<std::mutex> l(q_lock);
        stopping = true;
    }
    q_cv.notify_all();
    if (worker.joinable())
        worker.join();
}

std::future<void> DeviceState::enqueue(std::function<void()> fn)
{
    QueuedJob job;
    job.run = std::move(fn);
    auto fut = job.done.get_future();
    {
        std::lock_guard<std::mutex> l(q_lock);
        queue.push_back(std::move(job));
        if (!worker.joinable())
            worker = std::thread([this] { run_queue(); });
    }
    q_cv.notify_one();
    return fut;
}

void DeviceState::run_queue()
{
    std::unique_lock<std::mutex> l(q_lock);
    for (;;) {
        q_cv.wait(l, [this] { return stopping || !queue.empty(); });
        if (queue.empty())
            return;  // stopping, and every job has run
        QueuedJob job = std::move(queue.front());
        queue.pop_front();
        l.unlock();
        std::exception_ptr failed;
        try {
            job.run();
        } catch (...) {
            failed = std::current_exception();
        }
        // drop the job's scene before anyone sees it finished, so that its
        // slot is free once the caller's Scene is gone too
        job.run = nullptr;
        if (failed)
            job.done.set_exception(failed);
        else
            job.done.set_value();
        l.lock();
    }
}

}  // namespace detail
}  // namespace fpgray
