// SPDX-License-Identifier: MIT
// PCG32 (O'Neill): a small, fixed random sequence so that test rays are the
// same on every machine.
#ifndef FPGRAY_TEST_RNG_HPP
#define FPGRAY_TEST_RNG_HPP

#include <cstdint>

namespace fpgtest {

class Rng {
public:
    explicit Rng(uint64_t seq = 1) { seed(seq); }
    void seed(uint64_t seq)
    {
        state_ = 0u;
        inc_ = (seq << 1u) | 1u;
        next();
        state_ += 0x853c49e6748fea9bULL;
        next();
    }
    uint32_t next()
    {
        uint64_t old = state_;
        state_ = old * 0x5851f42d4c957f2dULL + inc_;
        uint32_t xorshifted = uint32_t(((old >> 18u) ^ old) >> 27u);
        uint32_t rot = uint32_t(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((~rot + 1u) & 31));
    }
    // uniform in [0, 1)
    float uniform() { return float(next() >> 8) * (1.0f / 16777216.0f); }
    uint32_t below(uint32_t n) { return uint32_t(uint64_t(next()) * n >> 32); }

private:
    uint64_t state_, inc_;
};

}  // namespace fpgtest

#endif
