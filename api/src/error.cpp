// SPDX-License-Identifier: MIT
#include "fpgray/error.hpp"

#include <cstring>
#include <sstream>

namespace fpgray {

const char *to_string(ErrorCode code)
{
    switch (code) {
    case ErrorCode::InvalidArgument: return "invalid argument";
    case ErrorCode::NoDevice: return "no such device";
    case ErrorCode::DeviceError: return "device error";
    case ErrorCode::Timeout: return "device timeout";
    case ErrorCode::SceneTooLarge: return "scene too large for card RAM";
    case ErrorCode::BadScene: return "bad scene";
    case ErrorCode::MeshFormat: return "mesh format";
    case ErrorCode::NotSupported: return "not supported by the card";
    case ErrorCode::System: return "system error";
    case ErrorCode::SceneLost: return "scene lost by a reset of the card";
    }
    return "unknown error";
}

static std::string compose(ErrorCode code, const std::string &what, int err,
                           uint32_t bits)
{
    std::ostringstream s;
    s << "fpgray: " << what;
    if (err)
        s << ": " << std::strerror(err) << " (errno " << err << ")";
    if (bits)
        s << " [card error bits 0x" << std::hex << bits << "]";
    s << " (" << to_string(code) << ")";
    return s.str();
}

Error::Error(ErrorCode code, const std::string &what, int sys_errno,
             uint32_t device_bits)
    : std::runtime_error(compose(code, what, sys_errno, device_bits)),
      code_(code), errno_(sys_errno), bits_(device_bits)
{
}

}  // namespace fpgray
