// SPDX-License-Identifier: MIT
// A small line chart written as PNG: log2 x axis, linear y axis, labelled
// ticks, a legend; like the thesis' figures 5.3 to 5.5.
#ifndef FPGRAY_EXAMPLES_PLOT_HPP
#define FPGRAY_EXAMPLES_PLOT_HPP

#include <string>
#include <vector>

namespace fpgex {

struct Series {
    std::string label;
    std::vector<double> x, y;
    unsigned char rgb[3];
};

void plot_png(const std::string &path, const std::string &title, const std::string &xlabel,
              const std::string &ylabel, const std::vector<Series> &series);

}  // namespace fpgex

#endif
