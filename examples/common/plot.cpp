// SPDX-License-Identifier: MIT
// The charts are gnuplot scripts: the script is written beside the images
// (FILE.gp) and run once; pngcairo draws the PNG, svg the SVG.
#include "plot.hpp"

#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

extern char **environ;

namespace fpgex {
namespace {

// a gnuplot single-quoted string: '' stands for one quote, nothing else
// is special (no escapes, no enhanced-text markup: the terminals are
// noenhanced)
std::string quote(const std::string &s)
{
    std::string q = "'";
    for (char c : s)
        q += c == '\'' ? std::string("''") : std::string(1, c);
    return q + "'";
}

std::string stem(const std::string &path)
{
    const size_t n = path.size();
    if (n > 4 && path.compare(n - 4, 4, ".png") == 0)
        return path.substr(0, n - 4);
    return path;
}

std::string colour(const unsigned char rgb[3])
{
    char b[16];
    std::snprintf(b, sizeof b, "#%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
    return b;
}

// Everything but the plot command: terminal, labels, axes, grid, legend.
// The batch axis is log2 with a tick per power of two (every other one on
// a wide range, a minor grid line between) printed as plain numbers, as in
// the thesis' figures; the legend goes below the chart, clear of the data.
void preamble(std::ostream &gp, const std::string &png, const std::string &title,
              const std::string &xlabel, const std::string &ylabel, double xmin, double xmax)
{
    const double octaves = std::log2(xmax / xmin);
    gp << "# drawn by fpgray (examples/common/plot.cpp); run `gnuplot FILE.gp` to redraw\n"
       << "set terminal pngcairo noenhanced size 960,600 font 'DejaVu Sans,13' linewidth 1.5\n"
       << "set output " << quote(png) << "\n"
       << "set title " << quote(title) << " font ',15'\n"
       << "set xlabel " << quote(xlabel) << "\n"
       << "set ylabel " << quote(ylabel) << "\n"
       << "set logscale x 2\n"
       << "set xrange [" << xmin << ":" << xmax << "]\n"
       << "set xtics " << (octaves > 12 ? 4 : 2) << " format '%.0f'\n"
       << "set mxtics " << (octaves > 12 ? 2 : 1) << "\n"
       << "set yrange [0:*]\n"
       << "set ytics format '%g'\n"
       << "set grid xtics mxtics ytics lt 1 lc rgb '#dcdcdc' lw 1, lt 1 lc rgb '#eeeeee' lw 1\n"
       << "set border 3 lw 1.2\n"
       << "set tics nomirror out\n"
       << "set key outside below center horizontal spacing 1.3 width 2\n";
}

void postamble(std::ostream &gp, const std::string &svg)
{
    gp << "set terminal svg noenhanced size 960,600 dynamic font 'DejaVu Sans,13' "
          "linewidth 1.5 background '#ffffff'\n"
       << "set output " << quote(svg) << "\n"
       << "replot\n"
       << "unset output\n";
}

std::string line_style(const unsigned char rgb[3], int k)
{
    static const int points[] = {7, 5, 9, 11, 13, 15};
    std::ostringstream s;
    s << "with linespoints lw 2 pt " << points[k % 6] << " ps 1.1 lc rgb '" << colour(rgb)
      << "'";
    return s.str();
}

// writes the script and runs gnuplot on it
void draw(const std::string &path, const std::string &script)
{
    const std::string gp_path = stem(path) + ".gp";
    {
        std::ofstream gp(gp_path);
        if (!gp || !(gp << script) || !gp.flush())
            throw std::runtime_error(gp_path + ": cannot write the plot script");
    }
    char arg0[] = "gnuplot";
    std::string file = gp_path;
    char *argv[] = {arg0, &file[0], nullptr};
    pid_t pid;
    const int err = posix_spawnp(&pid, "gnuplot", nullptr, nullptr, argv, environ);
    if (err)
        throw NoPlotter(std::string("cannot run gnuplot (") + std::strerror(err) +
                        "): the plots need it, e.g. Debian's gnuplot-nox");
    int status = 0;
    while (waitpid(pid, &status, 0) < 0)
        if (errno != EINTR)
            throw std::runtime_error(std::string("gnuplot: ") + std::strerror(errno));
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
        throw std::runtime_error("gnuplot failed on " + gp_path + " (its message is above)");
}

void check_path(const std::string &path)
{
    if (path.empty())
        throw std::runtime_error("plot: no output file name");
}

}  // namespace

void plot_png(const std::string &path, const std::string &title, const std::string &xlabel,
              const std::string &ylabel, const std::vector<Series> &series)
{
    check_path(path);
    double xmin = HUGE_VAL, xmax = -HUGE_VAL;
    for (const auto &s : series) {
        if (s.x.size() != s.y.size())
            throw std::runtime_error("plot: series '" + s.label + "' has " +
                                     std::to_string(s.x.size()) + " x but " +
                                     std::to_string(s.y.size()) + " y values");
        for (double x : s.x) {
            if (!(x > 0))
                throw std::runtime_error("plot: x must be positive on a log axis");
            xmin = std::min(xmin, x);
            xmax = std::max(xmax, x);
        }
    }
    if (xmin > xmax)
        throw std::runtime_error("plot: nothing to draw");
    if (xmax == xmin)
        xmax = xmin * 2;
    std::ostringstream gp;
    gp.precision(17);
    preamble(gp, path, title, xlabel, ylabel, xmin, xmax);
    // the data inline, one datablock per series
    for (size_t k = 0; k < series.size(); ++k) {
        gp << "$s" << k << " << EOD\n";
        for (size_t i = 0; i < series[k].x.size(); ++i)
            gp << series[k].x[i] << ' ' << series[k].y[i] << '\n';
        gp << "EOD\n";
    }
    gp << "plot ";
    for (size_t k = 0; k < series.size(); ++k)
        gp << (k ? ", \\\n     " : "") << "$s" << k << " using 1:2 "
           << line_style(series[k].rgb, int(k)) << " title " << quote(series[k].label);
    gp << "\n";
    postamble(gp, stem(path) + ".svg");
    draw(path, gp.str());
}

void plot_csv(const std::string &csv, const std::string &path, const std::string &title,
              const std::string &xlabel, const std::string &ylabel,
              const std::vector<CsvLine> &lines)
{
    check_path(path);
    // the x range from the CSV's first column (header line skipped)
    std::ifstream in(csv);
    if (!in)
        throw std::runtime_error(csv + ": cannot open");
    std::string row;
    std::getline(in, row);
    double xmin = HUGE_VAL, xmax = -HUGE_VAL;
    while (std::getline(in, row)) {
        const double x = std::strtod(row.c_str(), nullptr);
        if (x > 0) {
            xmin = std::min(xmin, x);
            xmax = std::max(xmax, x);
        }
    }
    if (xmin > xmax)
        throw std::runtime_error(csv + ": no rows with a positive first column");
    if (xmax == xmin)
        xmax = xmin * 2;
    std::ostringstream gp;
    preamble(gp, path, title, xlabel, ylabel, xmin, xmax);
    gp << "set datafile separator ','\n"
       << "set datafile columnheaders\n"
       << "plot ";
    for (size_t k = 0; k < lines.size(); ++k)
        gp << (k ? ", \\\n     " : "") << quote(csv) << " using 1:" << lines[k].column << ' '
           << line_style(lines[k].rgb, int(k)) << " title " << quote(lines[k].label);
    gp << "\n";
    postamble(gp, stem(path) + ".svg");
    draw(path, gp.str());
}

}  // namespace fpgex
