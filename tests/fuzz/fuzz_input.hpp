// SPDX-License-Identifier: MIT
// The fuzzers' view of their input: a cursor that hands out bytes, words
// and floats and answers zeros once the data is used up (so every input,
// however short, is a complete run), and the check that turns a broken
// invariant into a crash libFuzzer records.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace fuzz {

class Input {
public:
    Input(const uint8_t *data, size_t size) : p_(data), n_(size) {}

    bool empty() const { return n_ == 0; }
    size_t left() const { return n_; }

    uint8_t u8()
    {
        if (!n_)
            return 0;
        --n_;
        return *p_++;
    }
    uint16_t u16() { return uint16_t(u8() | (u8() << 8)); }
    uint32_t u32() { return uint32_t(u16()) | (uint32_t(u16()) << 16); }
    float f32()
    {
        uint32_t w = u32();
        float f;
        std::memcpy(&f, &w, 4);
        return f;
    }
    // n bytes (zeros past the end)
    void bytes(void *dst, size_t n)
    {
        size_t k = n < n_ ? n : n_;
        std::memcpy(dst, p_, k);
        std::memset(static_cast<uint8_t *>(dst) + k, 0, n - k);
        p_ += k;
        n_ -= k;
    }

private:
    const uint8_t *p_;
    size_t n_;
};

[[noreturn]] inline void fail(const char *what, const char *file, int line)
{
    std::fprintf(stderr, "%s:%d: invariant broken: %s\n", file, line, what);
    std::abort();
}

}  // namespace fuzz

#define FUZZ_CHECK(cond) \
    do { \
        if (!(cond)) \
            ::fuzz::fail(#cond, __FILE__, __LINE__); \
    } while (0)
