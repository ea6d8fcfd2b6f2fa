// SPDX-License-Identifier: MIT
// Line charts of throughput against batch size, drawn by gnuplot (Debian's
// gnuplot-nox, its pngcairo and svg terminals): a log2 batch axis, a linear
// y axis from 0, labelled axes, one line per device or design and a legend,
// like the thesis' figures 5.3 to 5.6. Each call writes FILE.png, FILE.svg
// beside it and FILE.gp, the gnuplot script that draws both again.
#ifndef FPGRAY_EXAMPLES_PLOT_HPP
#define FPGRAY_EXAMPLES_PLOT_HPP

#include <stdexcept>
#include <string>
#include <vector>

namespace fpgex {

// Thrown when gnuplot cannot be started (not installed): the data (CSV and
// the .gp script) is written all the same, so a caller may go on without
// the picture. Every other failure is a plain std::runtime_error.
struct NoPlotter : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct Series {
    std::string label;
    std::vector<double> x, y;
    unsigned char rgb[3];
};

// The series as given (each its own x values). path ends in .png; the SVG
// and the script take its name with .svg and .gp. Throws std::runtime_error
// with the reason if gnuplot is missing or fails.
void plot_png(const std::string &path, const std::string &title, const std::string &xlabel,
              const std::string &ylabel, const std::vector<Series> &series);

// A line from a CSV file with a header line: y = column `column` (1-based,
// as gnuplot counts) against x = column 1.
struct CsvLine {
    int column;
    std::string label;
    unsigned char rgb[3];
};

// The same chart straight from a CSV, which stays the source of truth: the
// script reads the CSV, so editing or re-running it redraws from the data.
void plot_csv(const std::string &csv, const std::string &path, const std::string &title,
              const std::string &xlabel, const std::string &ylabel,
              const std::vector<CsvLine> &lines);

}  // namespace fpgex

#endif
