// SPDX-License-Identifier: MIT
// 8-bit RGB PNG output through libpng.
#ifndef FPGRAY_EXAMPLES_PNG_WRITER_HPP
#define FPGRAY_EXAMPLES_PNG_WRITER_HPP

#include <cstdint>
#include <string>
#include <vector>

namespace fpgex {

// rgb: width * height * 3 bytes, rows top to bottom. Throws std::runtime_error.
void write_png(const std::string &path, int width, int height, const std::vector<uint8_t> &rgb);

}  // namespace fpgex

#endif
