// One row of make bench's summary (build/bench/bench.csv): the C++ side of
// scripts/bench-row.sh, same columns, appended to BENCH_DIR/rows/GROUP.csv.
#pragma once

#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace fpgbench {

struct BenchRow {
    std::string target;    // the target, e.g. "kdintersect"
    std::string scene;     // the case: scene, ray set, size
    std::string metric;    // what was measured, e.g. "bounce Mrays/s"
    double value = 0;
    std::string unit;
    std::string baseline;  // what it is compared with, e.g. "embree rtcIntersect1"
    double baseline_value = 0;
};

// the group's file is cleared by the first row a run writes to it
class BenchRows {
public:
    BenchRows(const std::string &bench_dir, const std::string &group)
        : path_(std::filesystem::path(bench_dir) / "rows" / (group + ".csv"))
    {
        std::filesystem::create_directories(path_.parent_path());
        std::ofstream(path_, std::ios::trunc);
    }

    void add(const BenchRow &r) const
    {
        std::ofstream f(path_, std::ios::app);
        f << r.target << ',' << r.scene << ',' << r.metric << ',' << r.value << ',' << r.unit << ','
          << r.baseline << ',' << r.baseline_value << ',';
        if (r.baseline_value != 0)
            f << r.value / r.baseline_value;
        f << '\n';
        if (!f.flush())
            throw std::runtime_error(path_.string() + ": cannot write");
    }

private:
    std::filesystem::path path_;
};

} // namespace fpgbench
