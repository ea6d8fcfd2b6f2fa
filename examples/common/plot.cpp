// SPDX-License-Identifier: MIT
#include "plot.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "png_writer.hpp"

namespace fpgex {
namespace {

// 5x7 glyphs, one byte per row (bit 4 = leftmost): digits, A-Z, punctuation
struct Glyph {
    char c;
    unsigned char rows[7];
};
const Glyph kFont[] = {
    {'0', {14, 17, 19, 21, 25, 17, 14}}, {'1', {4, 12, 4, 4, 4, 4, 14}},
    {'2', {14, 17, 1, 2, 4, 8, 31}},     {'3', {31, 2, 4, 2, 1, 17, 14}},
    {'4', {2, 6, 10, 18, 31, 2, 2}},     {'5', {31, 16, 30, 1, 1, 17, 14}},
    {'6', {6, 8, 16, 30, 17, 17, 14}},   {'7', {31, 1, 2, 4, 8, 8, 8}},
    {'8', {14, 17, 17, 14, 17, 17, 14}}, {'9', {14, 17, 17, 15, 1, 2, 12}},
    {'A', {14, 17, 17, 31, 17, 17, 17}}, {'B', {30, 17, 17, 30, 17, 17, 30}},
    {'C', {14, 17, 16, 16, 16, 17, 14}}, {'D', {30, 17, 17, 17, 17, 17, 30}},
    {'E', {31, 16, 16, 30, 16, 16, 31}}, {'F', {31, 16, 16, 30, 16, 16, 16}},
    {'G', {14, 17, 16, 23, 17, 17, 15}}, {'H', {17, 17, 17, 31, 17, 17, 17}},
    {'I', {14, 4, 4, 4, 4, 4, 14}},      {'J', {7, 2, 2, 2, 2, 18, 12}},
    {'K', {17, 18, 20, 24, 20, 18, 17}}, {'L', {16, 16, 16, 16, 16, 16, 31}},
    {'M', {17, 27, 21, 21, 17, 17, 17}}, {'N', {17, 17, 25, 21, 19, 17, 17}},
    {'O', {14, 17, 17, 17, 17, 17, 14}}, {'P', {30, 17, 17, 30, 16, 16, 16}},
    {'Q', {14, 17, 17, 17, 21, 18, 13}}, {'R', {30, 17, 17, 30, 20, 18, 17}},
    {'S', {15, 16, 16, 14, 1, 1, 30}},   {'T', {31, 4, 4, 4, 4, 4, 4}},
    {'U', {17, 17, 17, 17, 17, 17, 14}}, {'V', {17, 17, 17, 17, 17, 10, 4}},
    {'W', {17, 17, 17, 21, 21, 21, 10}}, {'X', {17, 17, 10, 4, 10, 17, 17}},
    {'Y', {17, 17, 10, 4, 4, 4, 4}},     {'Z', {31, 1, 2, 4, 8, 16, 31}},
    {'.', {0, 0, 0, 0, 0, 12, 12}},      {'/', {1, 1, 2, 4, 8, 16, 16}},
    {'-', {0, 0, 0, 31, 0, 0, 0}},       {'(', {2, 4, 8, 8, 8, 4, 2}},
    {')', {8, 4, 2, 2, 2, 4, 8}},        {':', {0, 12, 12, 0, 12, 12, 0}},
    {',', {0, 0, 0, 0, 12, 4, 8}},
};

struct Canvas {
    int w, h;
    std::vector<uint8_t> px;
    Canvas(int w_, int h_) : w(w_), h(h_), px(size_t(w_) * size_t(h_) * 3, 255) {}
    void dot(int x, int y, const unsigned char c[3])
    {
        if (x < 0 || y < 0 || x >= w || y >= h)
            return;
        for (int k = 0; k < 3; ++k)
            px[(size_t(y) * size_t(w) + size_t(x)) * 3 + size_t(k)] = c[k];
    }
    void line(double x0, double y0, double x1, double y1, const unsigned char c[3], int thick = 1)
    {
        const int n = int(std::max(std::fabs(x1 - x0), std::fabs(y1 - y0))) + 1;
        for (int i = 0; i <= n; ++i) {
            const double t = double(i) / n;
            for (int dx = 0; dx < thick; ++dx)
                for (int dy = 0; dy < thick; ++dy)
                    dot(int(x0 + t * (x1 - x0)) + dx, int(y0 + t * (y1 - y0)) + dy, c);
        }
    }
    void text(int x, int y, const std::string &s, const unsigned char c[3], bool vertical = false)
    {
        for (char ch : s) {
            const char u = char(std::toupper(static_cast<unsigned char>(ch)));
            for (const auto &g : kFont)
                if (g.c == u)
                    for (int r = 0; r < 7; ++r)
                        for (int b = 0; b < 5; ++b)
                            if (g.rows[r] & (16 >> b)) {
                                if (vertical)
                                    dot(x + r, y - b, c);
                                else
                                    dot(x + b, y + r, c);
                            }
            if (vertical)
                y -= 6;
            else
                x += 6;
        }
    }
};

std::string num(double v)
{
    char b[32];
    if (v >= 1000 && std::fmod(v, 1024) == 0)
        std::snprintf(b, sizeof b, "%gK", v / 1024);
    else
        std::snprintf(b, sizeof b, "%g", v);
    return b;
}

}  // namespace

void plot_png(const std::string &path, const std::string &title, const std::string &xlabel,
              const std::string &ylabel, const std::vector<Series> &series)
{
    const int W = 720, H = 440, L = 70, R = 20, T = 40, B = 50;
    Canvas cv(W, H);
    const unsigned char black[3] = {0, 0, 0}, grey[3] = {215, 215, 215};
    double xmin = 1e300, xmax = -1e300, ymax = 0;
    for (const auto &s : series)
        for (size_t i = 0; i < s.x.size(); ++i) {
            xmin = std::min(xmin, s.x[i]);
            xmax = std::max(xmax, s.x[i]);
            ymax = std::max(ymax, s.y[i]);
        }
    if (!(xmax > xmin))
        xmax = xmin * 2;
    // a round y scale
    const double mag = std::pow(10, std::floor(std::log10(std::max(ymax, 1e-9))));
    double step = mag;
    while (ymax / step > 8)
        step *= 2;
    while (ymax / step < 3)
        step /= 2;
    const double ytop = std::ceil(ymax / step) * step;
    const double lx0 = std::log2(xmin), lx1 = std::log2(xmax);
    auto X = [&](double x) { return L + (std::log2(x) - lx0) / (lx1 - lx0) * (W - L - R); };
    auto Y = [&](double y) { return H - B - y / ytop * (H - T - B); };
    for (double y = 0; y <= ytop + 1e-9; y += step) {
        cv.line(L, Y(y), W - R, Y(y), grey);
        const std::string s = num(y);
        cv.text(L - 6 - 6 * int(s.size()), int(Y(y)) - 3, s, black);
    }
    for (double x = std::exp2(std::ceil(lx0)); x <= xmax * 1.0001; x *= 2) {
        cv.line(X(x), T, X(x), H - B, grey);
        const std::string s = num(x);
        if (int(std::log2(x)) % 2 == 0 || lx1 - lx0 < 9)
            cv.text(int(X(x)) - 3 * int(s.size()), H - B + 6, s, black);
    }
    cv.line(L, H - B, W - R, H - B, black);
    cv.line(L, T, L, H - B, black);
    cv.text(L, 12, title, black);
    cv.text(W / 2 - 3 * int(xlabel.size()), H - 18, xlabel, black);
    cv.text(12, H / 2 + 3 * int(ylabel.size()), ylabel, black, true);
    int ly = T + 6;
    for (const auto &s : series) {
        for (size_t i = 1; i < s.x.size(); ++i)
            cv.line(X(s.x[i - 1]), Y(s.y[i - 1]), X(s.x[i]), Y(s.y[i]), s.rgb, 2);
        for (size_t i = 0; i < s.x.size(); ++i)
            cv.line(X(s.x[i]) - 2, Y(s.y[i]) - 2, X(s.x[i]) - 2, Y(s.y[i]) - 2, s.rgb, 5);
        cv.line(W - R - 170, ly + 3, W - R - 150, ly + 3, s.rgb, 3);
        cv.text(W - R - 144, ly, s.label, black);
        ly += 12;
    }
    write_png(path, W, H, cv.px);
}

}  // namespace fpgex
