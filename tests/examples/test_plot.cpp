// The plots (examples/common/plot.cpp) read back from their SVG: every
// data point must sit where the chart's own tick labels say it belongs (log2
// batch axis, linear y axis), the labels and the legend must be there, the
// PNG must be a PNG of the stated size, and bad input must say what is wrong.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <functional>
#include <cstdlib>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include "plot.hpp"

namespace {

std::string slurp(const std::string &path)
{
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}

struct Chart {
    std::map<double, double> xtick, ytick;  // label value -> pixel coordinate
    double axis_y = 0;                      // the pixel row of the x axis
    std::map<std::string, std::vector<std::pair<double, double>>> points;  // by colour
};

// a tick is its mark, <path d='Mx0,y0 Lx1,y1'/>, then its label
// <g transform="translate(..)" ...><text>N</text>: vertical marks are the x
// axis', horizontal ones the y axis'. Point marks are
// <use ... transform='translate(x,y) ...' color='rgb(r, g, b)'/>.
Chart read_svg(const std::string &svg)
{
    Chart c;
    const std::regex tick(
        R"re(d='M([0-9.]+),([0-9.]+) L([0-9.]+),([0-9.]+)\s*'/>\s*<g transform="translate\([0-9.]+,([0-9.]+)\)[^>]*>\s*<text>([0-9.]+)</text>)re");
    for (std::sregex_iterator it(svg.begin(), svg.end(), tick), end; it != end; ++it) {
        const double x0 = std::stod((*it)[1]), y0 = std::stod((*it)[2]);
        const double x1 = std::stod((*it)[3]), y1 = std::stod((*it)[4]);
        const double v = std::stod((*it)[6]);
        if (x0 == x1) {
            c.xtick[v] = x0;
            c.axis_y = std::max(c.axis_y, std::max(y0, y1));
        } else if (y0 == y1) {
            c.ytick[v] = y0;
        }
    }
    const std::regex mark(R"re(<use [^>]*translate\(([0-9.]+),([0-9.]+)\)[^>]*color='(rgb\([^)]*\))')re");
    for (std::sregex_iterator it(svg.begin(), svg.end(), mark), end; it != end; ++it) {
        const double x = std::stod((*it)[1]), y = std::stod((*it)[2]);
        if (y < c.axis_y - 10)  // in the chart, not the legend below it
            c.points[std::regex_replace((*it)[3].str(), std::regex(" "), "")].push_back({x, y});
    }
    return c;
}

// where a value belongs from the two outermost tick labels of an axis
double pixel(const std::map<double, double> &ticks, double v, bool log)
{
    const auto lo = *ticks.begin(), hi = *ticks.rbegin();
    const double f = log ? (std::log2(v) - std::log2(lo.first)) / (std::log2(hi.first) - std::log2(lo.first))
                         : (v - lo.first) / (hi.first - lo.first);
    return lo.second + f * (hi.second - lo.second);
}

class PlotTest : public ::testing::Test {
protected:
    std::string dir;
    void SetUp() override
    {
        char tmpl[] = "/tmp/fpgray-plot-XXXXXX";
        ASSERT_NE(mkdtemp(tmpl), nullptr);
        dir = tmpl;
    }
    void TearDown() override { (void)std::system(("rm -rf " + dir).c_str()); }

    void expect_chart(const std::string &stem, const std::vector<double> &x,
                      const std::map<std::string, std::vector<double>> &y_by_colour)
    {
        const std::string png = slurp(stem + ".png");
        ASSERT_GE(png.size(), 24u);
        EXPECT_EQ(png.substr(0, 8), "\x89PNG\r\n\x1a\n");
        auto be32 = [&](size_t at) {
            return (unsigned(uint8_t(png[at])) << 24) | (unsigned(uint8_t(png[at + 1])) << 16) |
                   (unsigned(uint8_t(png[at + 2])) << 8) | unsigned(uint8_t(png[at + 3]));
        };
        EXPECT_EQ(be32(16), 960u);
        EXPECT_EQ(be32(20), 600u);
        const std::string svg = slurp(stem + ".svg");
        for (const char *s : {"Throughput against batch size", "rays per batch", "krays/s",
                              "card (emu)", "Embree it's"})
            EXPECT_NE(svg.find(s), std::string::npos) << s;
        const Chart c = read_svg(svg);
        ASSERT_GE(c.xtick.size(), 3u);
        ASSERT_GE(c.ytick.size(), 3u);
        // a log2 axis: every power of two between the ends, equally spaced
        double step = 0;
        for (auto it = std::next(c.xtick.begin()); it != c.xtick.end(); ++it) {
            const auto prev = *std::prev(it);
            EXPECT_DOUBLE_EQ(std::log2(it->first / prev.first), std::log2(c.xtick.rbegin()->first / c.xtick.begin()->first) / double(c.xtick.size() - 1));
            const double d = (it->second - prev.second) / std::log2(it->first / prev.first);
            if (step) {
                EXPECT_NEAR(d, step, 0.6);
            }
            step = d;
        }
        for (const auto &[colour, y] : y_by_colour) {
            auto it = c.points.find(colour);
            ASSERT_NE(it, c.points.end()) << colour;
            ASSERT_EQ(it->second.size(), x.size()) << colour;
            for (size_t i = 0; i < x.size(); ++i) {
                EXPECT_NEAR(it->second[i].first, pixel(c.xtick, x[i], true), 1.0) << colour << i;
                EXPECT_NEAR(it->second[i].second, pixel(c.ytick, y[i], false), 1.0) << colour << i;
            }
        }
    }
};

const std::vector<double> kX = {1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1024, 2048};
std::vector<double> card_y()
{
    std::vector<double> y;
    for (double x : kX)
        y.push_back(900 * x / (x + 40));
    return y;
}
const std::vector<double> kEmbree(kX.size(), 650);

TEST_F(PlotTest, SeriesLandWhereTheAxesSay)
{
    fpgex::plot_png(dir + "/s.png", "Throughput against batch size", "rays per batch",
                    "krays/s", {{"card (emu)", kX, card_y(), {200, 40, 30}},
                                {"Embree it's", kX, kEmbree, {30, 90, 200}}});
    expect_chart(dir + "/s", kX, {{"rgb(200,40,30)", card_y()}, {"rgb(30,90,200)", kEmbree}});
    EXPECT_NE(slurp(dir + "/s.gp").find("set logscale x 2"), std::string::npos);
}

TEST_F(PlotTest, CsvColumnsLandWhereTheAxesSay)
{
    {
        std::ofstream csv(dir + "/t.csv");
        csv << "batch_size,batches,card,embree\n";
        for (size_t i = 0; i < kX.size(); ++i)
            csv << kX[i] << ",7," << card_y()[i] << ',' << kEmbree[i] << '\n';
    }
    fpgex::plot_csv(dir + "/t.csv", dir + "/t.png", "Throughput against batch size",
                    "rays per batch", "krays/s",
                    {{3, "card (emu)", {200, 40, 30}}, {4, "Embree it's", {30, 90, 200}}});
    expect_chart(dir + "/t", kX, {{"rgb(200,40,30)", card_y()}, {"rgb(30,90,200)", kEmbree}});
    // the script reads the CSV: the CSV stays the source of truth
    EXPECT_NE(slurp(dir + "/t.gp").find("t.csv' using 1:3"), std::string::npos);
}

void expect_error(const std::function<void()> &f, const std::string &what)
{
    try {
        f();
        ADD_FAILURE() << "no error; expected " << what;
    } catch (const std::runtime_error &e) {
        EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
}

TEST_F(PlotTest, BadInputSaysWhat)
{
    expect_error([&] { fpgex::plot_csv(dir + "/none.csv", dir + "/n.png", "t", "x", "y", {}); },
                 "none.csv: cannot open");
    expect_error([&] { fpgex::plot_png(dir + "/n.png", "t", "x", "y", {{"a", {1, 2}, {3}, {0, 0, 0}}}); },
                 "2 x but 1 y");
    expect_error([&] { fpgex::plot_png(dir + "/n.png", "t", "x", "y", {{"a", {0, 2}, {3, 4}, {0, 0, 0}}}); },
                 "positive");
    expect_error([&] { fpgex::plot_png(dir + "/no/such/dir/n.png", "t", "x", "y", {{"a", {1, 2}, {3, 4}, {0, 0, 0}}}); },
                 "cannot write");
    const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
    setenv("PATH", dir.c_str(), 1);  // no gnuplot there
    expect_error([&] { fpgex::plot_png(dir + "/n.png", "t", "x", "y", {{"a", {1, 2}, {3, 4}, {0, 0, 0}}}); },
                 "cannot run gnuplot");
    setenv("PATH", path.c_str(), 1);
}

}  // namespace
