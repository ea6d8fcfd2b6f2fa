// SPDX-License-Identifier: MIT
// The in-process card: emulator/core behind the same transfer contract as
// the kernel driver, running the same period schedule.
#include <time.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "backend.hpp"
#include "fpgray/schedule.h"
#include "fpgray_card.h"
#include "timing_design.h"

namespace fpgray {

std::string describe_card_errors(uint32_t bits)
{
    static const char *names[] = {"bad command", "RAM range", "bad scene", "ray error",
                                  "output buffer overflow", "not synthesized", "watchdog reset",
                                  "unused", "DMA error"};
    std::string s;
    for (unsigned i = 0; i < sizeof(names) / sizeof(names[0]); ++i)
        if (bits & (1u << i))
            s += (s.empty() ? "" : ", ") + std::string(names[i]);
    return s;
}

const char *schedule_error(int rc)
{
    switch (rc) {
    case FPG_SCHED_E_UNITS: return "unit count must be 1 .. 16,777,215";
    case FPG_SCHED_E_PATTERN: return "read and write pattern must be 0 .. 255 and not both 0";
    case FPG_SCHED_E_OFFSET: return "write-after-read offset is beyond the transfer";
    case FPG_SCHED_E_OVERFLOW: return "the card's output buffer would overflow (offset too large)";
    default: return "bad transfer";
    }
}

namespace {

// The card's clock is its watchdog's (a timeout of milliseconds): the
// coarse monotonic clock, a few ns a read against tens for the precise one
// on a VM's kvm-clock, read once per DMA period of every transfer.
uint64_t now_ns()
{
    timespec ts;
    clock_gettime(CLOCK_MONOTONIC_COARSE, &ts);
    return uint64_t(ts.tv_sec) * 1000000000ull + uint64_t(ts.tv_nsec);
}

// Faults the in-process card can be told to have, so that the library's
// recovery is testable without a card (docs/api.md, "Fault injection").
struct EmuFaults {
    // stop taking input in the first transfer with more input blocks than
    // this, after that many (command block included), until
    // the host gives up on the transfer; then work again (0: never)
    uint64_t stall_after = 0;
    uint64_t reset_at = 0;  // reset the card before this transfer (1-based; 0: never), as
                            // the driver does after a timeout or a signal
};

fpg_card_config parse_spec(const std::string &spec, EmuFaults *faults)
{
    fpg_card_config cfg;
    fpg_card_config_default(&cfg);
    cfg.threads = std::max(1u, std::min(16u, std::thread::hardware_concurrency()));
    if (const char *t = std::getenv("FPGRAY_EMU_THREADS"))
        cfg.threads = unsigned(std::max(1L, std::strtol(t, nullptr, 10)));
    auto colon = spec.find(':');
    if (colon == std::string::npos)
        return cfg;
    std::string rest = spec.substr(colon + 1);
    // design= takes the rest of the spec: a design spec has commas of its
    // own ("design=custom,traversal=4,cache=256"), so it comes last
    const size_t dpos = rest.rfind("design=", std::string::npos);
    if (dpos != std::string::npos && (dpos == 0 || rest[dpos - 1] == ',')) {
        const std::string design = rest.substr(dpos + 7);
        if (design.empty() || design.size() >= sizeof(cfg.design))
            throw Error(ErrorCode::NoDevice, "emu option 'design' needs a design spec of at most " +
                                                 std::to_string(sizeof(cfg.design) - 1) +
                                                 " characters");
        std::snprintf(cfg.design, sizeof(cfg.design), "%s", design.c_str());
        rest.resize(dpos ? dpos - 1 : 0);
    }
    std::stringstream ss(rest);
    std::string item;
    while (std::getline(ss, item, ',')) {
        auto eq = item.find('=');
        if (eq == std::string::npos)
            throw Error(ErrorCode::NoDevice, "emu option '" + item + "' is not key=value");
        const std::string key = item.substr(0, eq), val = item.substr(eq + 1);
        char *end = nullptr;
        const unsigned long long v = std::strtoull(val.c_str(), &end, 0);
        if (val.empty() || *end)
            throw Error(ErrorCode::NoDevice, "emu option '" + key + "' needs a number");
        if (key == "threads")
            cfg.threads = unsigned(v);
        else if (key == "functions")
            cfg.functions = uint32_t(v);
        else if (key == "ram_mib")
            cfg.ram_lines = uint64_t(v) * 1024 * 1024 / 16;
        else if (key == "outbuf")
            cfg.outbuf_blocks = uint32_t(v);
        else if (key == "fault_stall_after")
            faults->stall_after = v;
        else if (key == "fault_reset_at")
            faults->reset_at = v;
        else if (key == "card")
            (void)v;  // only the card's name: "emu:card=1" is another card than "emu"
        else
            throw Error(ErrorCode::NoDevice,
                        "unknown emu option '" + key +
                            "' (card, threads, functions, ram_mib, outbuf, "
                            "fault_stall_after, fault_reset_at, design)");
    }
    return cfg;
}

class EmuBackend : public Backend {
public:
    explicit EmuBackend(const std::string &spec) : spec_(spec)
    {
        fpg_card_config cfg = parse_spec(spec, &faults_);
        if (cfg.design[0]) {
            fpg_design d;
            char why[160];
            if (fpg_design_parse(cfg.design, &d, why, sizeof(why)))
                throw Error(ErrorCode::NoDevice, std::string("emu: ") + why);
        }
        card_ = fpg_card_new(&cfg, now_ns());
        if (!card_)
            throw Error(ErrorCode::NoDevice, "emu: the card configuration is out of range or "
                                             "memory is short (" + spec + ")");
        zeros_.resize(FPG_DMA_PERIOD_BLOCKS);
        std::memset(zeros_.data(), 0, zeros_.size() * sizeof(fpg_block));
        scratch_.resize(FPG_DMA_PERIOD_BLOCKS);
    }
    ~EmuBackend() override { fpg_card_free(card_); }

    // One lock for the whole call (taken again between periods, so that
    // register reads from other threads get in during a long transfer): a
    // one-ray call, the thesis' pbrt usage, takes it once.
    void transfer(const Transfer &t) override
    {
        std::unique_lock<std::mutex> lock(card_lock_);
        fpg_sched s;
        const int rc = fpg_sched_init(&s, t.command, t.read_pattern, t.write_pattern, t.offset,
                                      fpg_card_read_register(card_, FPG_REG_OUTBUF_SIZE));
        if (rc != FPG_SCHED_OK)
            throw Error(ErrorCode::InvalidArgument, schedule_error(rc));
        if ((s.in_blocks > 1 && !t.src) || (s.out_blocks && !t.dst))
            throw Error(ErrorCode::InvalidArgument, "transfer: null source or destination");
        const auto *src = static_cast<const fpg_block *>(t.src);
        auto *dst = static_cast<fpg_block *>(t.dst);
        const uint32_t err_before = fpg_card_read_register(card_, FPG_REG_ERROR);

        inject_reset_fault_locked();
        sent_ = 0;
        fpg_block cmd{};
        cmd.w[0] = t.command;
        cmd.w[1] = t.arg;
        fpg_sched_iter it{};
        fpg_period rd{}, wr{};
        try {
            bool first = true;
            while (fpg_sched_next(&s, &it, &rd, &wr)) {
                if (!first) {
                    lock.unlock();
                    lock.lock();
                }
                first = false;
                fpg_card_tick(card_, now_ns());
                if (rd.active)
                    send_period(rd, cmd, src);
                if (wr.active)
                    receive_period(wr, dst);
            }
        } catch (...) {
            lock.unlock();
            recover();
            throw;
        }
        const uint32_t err = fpg_card_read_register(card_, FPG_REG_ERROR);
        const uint32_t fresh = err & ~err_before & kFatalCardErrors;
        const uint32_t stale = fpg_card_read_register(card_, FPG_REG_FINISHED);
        const bool busy = fpg_card_read_register(card_, FPG_REG_STATUS) &
                          (FPG_STATUS_ACTIVE | FPG_STATUS_PENDING);
        resets_after_ = fpg_card_read_register(card_, FPG_REG_RESETS);
        if (fresh)
            fpg_card_mmio_write(card_, FPG_REG_OFFSET(FPG_REG_ERROR), fresh);
        if (fresh || stale || busy) {
            lock.unlock();
            recover();
        }
        if (fresh)
            throw Error(ErrorCode::DeviceError,
                        "transfer failed: " + describe_card_errors(fresh), 0, fresh);
        if (busy)  // the units did not match what the command counts
            throw Error(ErrorCode::InvalidArgument,
                        "transfer left the card in the middle of its command (reset)");
        if (stale)  // drained by recover(), so the next transfer is not shifted
            throw Error(ErrorCode::InvalidArgument,
                        "transfer left " + std::to_string(stale) +
                            " result blocks unread: write pattern too small for the operation");
    }

    // What the card's reset counter read at the end of the transfer that
    // just succeeded, under the transfer's own lock (no second one).
    uint32_t resets_after_transfer() override { return resets_after_; }

    uint32_t read_register(uint32_t word) override { return reg(word); }

    void write_register(uint32_t word, uint32_t value) override
    {
        std::lock_guard<std::mutex> lock(card_lock_);
        fpg_card_mmio_write(card_, FPG_REG_OFFSET(word), value);
    }

    uint32_t reset() override
    {
        std::lock_guard<std::mutex> lock(card_lock_);
        fpg_card_mmio_write(card_, FPG_RST_RESET, FPG_RESET_KEY);
        const uint32_t ack = fpg_card_mmio_read(card_, FPG_RST_RESET);
        if (ack != FPG_RESET_ACK)
            throw Error(ErrorCode::DeviceError, "reset not acknowledged (read 0x" +
                                                    to_hex(ack) + ")");
        // the model is ready at once: no 500 ms settle time as on hardware
        return ack;
    }

    DeviceInfo info() override
    {
        DeviceInfo i;
        i.name = spec_;
        i.backend = "in-process card model";
        i.hw_version = reg(FPG_REG_VERSION);
        i.functions = reg(FPG_REG_FUNCTIONS);
        i.ram_lines = reg(FPG_REG_RAM_LINES);
        i.outbuf_blocks = reg(FPG_REG_OUTBUF_SIZE);
        i.resets = reg(FPG_REG_RESETS);
        return i;
    }

private:
    static std::string to_hex(uint32_t v)
    {
        std::ostringstream s;
        s << std::hex << v;
        return s.str();
    }

    uint32_t reg(uint32_t word)
    {
        std::lock_guard<std::mutex> lock(card_lock_);
        return fpg_card_read_register(card_, word);
    }

    // After a failed transfer the card may be in the middle of a command
    // (units still owed) or hold results nobody will read: the next
    // transfer would be shifted. Drain what is finished if the card is
    // idle, else reset it as the driver does (the library notices the reset
    // and declares the scenes lost).
    void recover()
    {
        std::lock_guard<std::mutex> lock(card_lock_);
        const uint32_t st = fpg_card_read_register(card_, FPG_REG_STATUS);
        if (st & (FPG_STATUS_ACTIVE | FPG_STATUS_PENDING | FPG_STATUS_STALLED)) {
            fpg_card_mmio_write(card_, FPG_RST_RESET, FPG_RESET_KEY);
            (void)fpg_card_mmio_read(card_, FPG_RST_RESET);
            return;
        }
        drain_locked();
    }

    void drain_locked()
    {
        const uint32_t left = fpg_card_read_register(card_, FPG_REG_FINISHED);
        if (left) {
            std::vector<fpg_block> junk(left);
            fpg_card_read(card_, junk.data(), junk.size());
        }
    }

    void inject_reset_fault_locked()
    {
        if (!faults_.reset_at || ++transfers_ != faults_.reset_at)
            return;
        fpg_card_mmio_write(card_, FPG_RST_RESET, FPG_RESET_KEY);
        (void)fpg_card_mmio_read(card_, FPG_RST_RESET);  // the driver takes the acknowledge
    }

    void write_all(const fpg_block *b, size_t n)
    {
        if (faults_.stall_after && !stalled_once_ && sent_ + n > faults_.stall_after) {
            // take the blocks up to the fault, then hang as a stuck function does
            const size_t before = size_t(faults_.stall_after - sent_);
            sent_ += fpg_card_write(card_, b, before);
            fpg_card_set_stalled(card_, 1);
            stalled_once_ = true;
            b += before;
            n -= before;
        }
        const size_t took = fpg_card_write(card_, b, n);
        sent_ += took;
        if (took != n && stalled_once_ && took == 0)
            fpg_card_set_stalled(card_, 0);  // the fault passes once the host gave up
        if (took != n)
            throw Error(ErrorCode::Timeout, "the card does not take input (hung)");
    }

    void send_period(const fpg_period &p, const fpg_block &cmd, const fpg_block *src)
    {
        size_t n = p.data_blocks;
        if (p.first_block == 0) {
            write_all(&cmd, 1);
            if (n > 1)
                write_all(src, n - 1);
        } else {
            write_all(src + (p.first_block - 1), n);
        }
        // The last period is padded with zero blocks, which the card ignores
        // once the command has all its units: the in-process card skips
        // them then (a one-ray call would move 1021 of them), and sends
        // them as the driver does only if the command still awaits units.
        if (n < FPG_DMA_PERIOD_BLOCKS &&
            (fpg_card_read_register(card_, FPG_REG_STATUS) & FPG_STATUS_ACTIVE))
            write_all(zeros_.data(), FPG_DMA_PERIOD_BLOCKS - n);
    }

    void receive_period(const fpg_period &p, fpg_block *dst)
    {
        // straight into the caller's buffer; the rest of a last, short
        // period (empty words, cropped by the driver) is read only if the
        // card has blocks there, so that it ends as the driver leaves it
        const size_t n = p.data_blocks;
        if (fpg_card_read(card_, dst + p.first_block, n) != n)
            throw Error(ErrorCode::Timeout, "the card did not deliver its results (hung)");
        if (n < FPG_DMA_PERIOD_BLOCKS && fpg_card_read_register(card_, FPG_REG_FINISHED))
            fpg_card_read(card_, scratch_.data(), FPG_DMA_PERIOD_BLOCKS - n);
    }

    std::string spec_;
    EmuFaults faults_;
    uint64_t transfers_ = 0;
    uint64_t sent_ = 0;  // input blocks of the current transfer taken by the card
    uint32_t resets_after_ = 0;  // FPG_REG_RESETS at the end of the last good transfer
    bool stalled_once_ = false;
    fpg_card *card_ = nullptr;
    std::mutex card_lock_;
    std::vector<fpg_block> zeros_, scratch_;
};

}  // namespace

std::unique_ptr<Backend> make_emu_backend(const std::string &spec)
{
    return std::make_unique<EmuBackend>(spec);
}

}  // namespace fpgray
