// SPDX-License-Identifier: MIT
// A progress bar on stderr: percentage, elapsed time, ETA and throughput.
#ifndef FPGRAY_EXAMPLES_PROGRESS_HPP
#define FPGRAY_EXAMPLES_PROGRESS_HPP

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace fpgex {

class Progress {
public:
    Progress(std::string label, bool enabled) : label_(std::move(label)), on_(enabled)
    {
        tty_ = isatty(2);
    }
    // fraction in [0, 1], rays traced so far
    void update(double fraction, double rays, bool force = false)
    {
        if (!on_)
            return;
        const double t = seconds();
        if (!force && t - last_ < (tty_ ? 0.1 : 2.0))
            return;
        last_ = t;
        const int width = 30, fill = int(fraction * width + 0.5);
        std::string bar(size_t(fill), '#');
        bar.resize(size_t(width), '.');
        const double eta = fraction > 0 ? t * (1 - fraction) / fraction : 0;
        std::fprintf(stderr, "%s%s [%s] %5.1f%%  %6.1fs elapsed  ETA %6.1fs  %7.2f Mrays/s%s",
                     tty_ ? "\r" : "", label_.c_str(), bar.c_str(), 100 * fraction, t, eta,
                     t > 0 ? rays / t / 1e6 : 0.0, tty_ ? "" : "\n");
        std::fflush(stderr);
    }
    void done(double rays)
    {
        update(1.0, rays, true);
        if (on_ && tty_)
            std::fputc('\n', stderr);
    }
    double seconds() const
    {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    }

private:
    std::string label_;
    bool on_, tty_ = false;
    double last_ = -1;
    std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

}  // namespace fpgex

#endif
