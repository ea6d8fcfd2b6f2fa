// SPDX-License-Identifier: MIT
// Errors of libfpgray: one exception type with a code, the errno of a
// failed system call and the card's error bits, so nothing fails silently.
#ifndef FPGRAY_ERROR_HPP
#define FPGRAY_ERROR_HPP

#include <cstdint>
#include <stdexcept>
#include <string>

#include "fpgray/api.hpp"

namespace fpgray {

enum class ErrorCode {
    InvalidArgument,   // a bad parameter from the caller
    NoDevice,          // the named device does not exist or cannot be opened
    DeviceError,       // the card reported an error (see device_bits())
    Timeout,           // the card did not answer
    SceneTooLarge,     // the compiled scene does not fit into card RAM
    BadScene,          // broken scene data (empty, non-finite vertices, ...)
    MeshFormat,        // a mesh file could not be read
    NotSupported,      // the card lacks the function (not synthesized)
    System,            // a system call failed (see sys_errno())
    SceneLost,         // the scene is gone: the card was reset (by reset(), the driver
                       // after a timeout or signal, the watchdog, or another user of
                       // the card); upload it again
};

FPGRAY_API const char *to_string(ErrorCode code);

class FPGRAY_API Error : public std::runtime_error {
public:
    Error(ErrorCode code, const std::string &what, int sys_errno = 0,
          uint32_t device_bits = 0);
    ErrorCode code() const noexcept { return code_; }
    int sys_errno() const noexcept { return errno_; }
    uint32_t device_bits() const noexcept { return bits_; }

private:
    ErrorCode code_;
    int errno_;
    uint32_t bits_;
};

}  // namespace fpgray

#endif
