// SPDX-License-Identifier: MIT
// FPGRAY_API marks what libfpgray exports; everything else in the shared
// library is hidden (-fvisibility=hidden), so the card model and the
// backends are not part of the ABI.
#ifndef FPGRAY_API_HPP
#define FPGRAY_API_HPP

#if defined(__GNUC__) || defined(__clang__)
#define FPGRAY_API __attribute__((visibility("default")))
#else
#define FPGRAY_API
#endif

#endif
