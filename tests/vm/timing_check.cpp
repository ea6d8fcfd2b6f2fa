// SPDX-License-Identifier: MIT
// The guest's check of a timed card through the driver (tests/vm/guest/
// 70-timing-sysfs.sh): the same scene and rays on /dev/fpgray0 (QEMU's
// -device fpgray,design=D) and on the in-process card with emu:design=D.
// The oracle is the in-process card model: the device is that model behind
// a PCI adapter and a driver, and its clock depends only on the commands
// (docs/timing.md). Checked, after each of two batches:
//   - the hits, bit for bit;
//   - every timing register read through the driver (READ_REG) against the
//     in-process card's;
//   - every file of /sys/class/fpgray/fpgray0/timing against the same
//     registers, in the format docs/driver.md gives;
//   - the design file against thesis table 5.1 (TRAVERSAL INTERSECT).
// usage: fpgray-timing-check MESH RAYS DESIGN TRAVERSAL INTERSECT SYSFS_DIR [DEVICE]
#include <cinttypes>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <fpgray/fpgray.hpp>
#include <fpgray/hw.h>

#include "dump_io.hpp"

namespace {

int failures = 0;

void check(bool ok, const std::string &what)
{
    std::printf("%s %s\n", ok ? "PASS" : "FAIL", what.c_str());
    if (!ok)
        ++failures;
}

std::string slurp(const std::string &path)
{
    std::ifstream f(path);
    std::stringstream ss;
    ss << f.rdbuf();
    return f ? ss.str() : std::string("(unreadable: ") + path + ")";
}

std::string centi(uint32_t v)
{
    char b[32];
    std::snprintf(b, sizeof b, "%u.%02u\n", v / 100, v % 100);
    return b;
}

std::string plain(uint64_t v) { return std::to_string(v) + "\n"; }

// Every timing register, read in word order (CYCLES_LO latches _HI).
std::vector<uint32_t> timing_words(fpgray::Device &dev)
{
    std::vector<uint32_t> w;
    for (uint32_t r = FPG_REG_TM_BASE; r <= FPG_REG_TM_LAST; ++r)
        w.push_back(dev.read_register(r));
    return w;
}

uint32_t at(const std::vector<uint32_t> &w, uint32_t reg) { return w[reg - FPG_REG_TM_BASE]; }

void check_sysfs(const std::string &dir, const std::vector<uint32_t> &w, const std::string &when)
{
    static const char *const kinds[] = {"nf", "nfp", "pif", "pf"};
    const uint64_t cycles = uint64_t(at(w, FPG_REG_TM_CYCLES_HI)) << 32 | at(w, FPG_REG_TM_CYCLES_LO);
    const struct {
        const char *file;
        std::string want;
    } files[] = {
        {"cycles", plain(cycles)},
        {"last_transfer_cycles", plain(at(w, FPG_REG_TM_LAST_CYCLES))},
        {"last_kdintersect_cycles", plain(at(w, FPG_REG_TM_LAST_KD))},
        {"raw_latency", centi(at(w, FPG_REG_TM_RAW_AVG))},
        {"output_latency", centi(at(w, FPG_REG_TM_OUT_AVG))},
        {"cache_latency", centi(at(w, FPG_REG_TM_CACHE_LAT))},
        {"ram_latency", centi(at(w, FPG_REG_TM_RAM_LAT))},
        {"hit_rate", centi(at(w, FPG_REG_TM_HIT_AVG))},
        {"max_in_flight", plain(at(w, FPG_REG_TM_IN_FLIGHT))},
        {"newray_stalls", plain(at(w, FPG_REG_TM_NEWRAY_STALLS))},
        {"stack_stalls", plain(at(w, FPG_REG_TM_STACK_STALLS))},
        {"fetch_stalls", plain(at(w, FPG_REG_TM_FETCH_STALLS))},
        {"overflows", plain(at(w, FPG_REG_TM_OVERFLOWS))},
    };
    for (const auto &f : files) {
        const std::string got = slurp(dir + "/" + f.file);
        check(got == f.want, when + ": sysfs timing/" + f.file + " = " + f.want.substr(0, f.want.size() - 1) +
                                 (got == f.want ? "" : " (driver: " + got + ")"));
    }
    std::string want;
    for (uint32_t k = 0; k < at(w, FPG_REG_TM_FETCHERS) && k < 64; ++k) {
        const uint32_t v = at(w, FPG_REG_TM_FETCHER + k);
        const uint32_t kind = v >> FPG_TM_FETCHER_KIND_SHIFT, rate = v & FPG_TM_FETCHER_RATE_MASK;
        char b[64];
        std::snprintf(b, sizeof b, "%s %u %u.%02u\n", kind < 4 ? kinds[kind] : "?",
                      (v >> FPG_TM_FETCHER_INST_SHIFT) & 0xff, rate / 100, rate % 100);
        want += b;
    }
    const std::string got = slurp(dir + "/fetchers");
    check(got == want && !want.empty(),
          when + ": sysfs timing/fetchers, " + std::to_string(at(w, FPG_REG_TM_FETCHERS)) + " lines" +
              (got == want ? "" : "\n--- driver:\n" + got + "--- in-process:\n" + want));
}

}  // namespace

int main(int argc, char **argv)
{
    if (argc != 7 && argc != 8) {
        std::fprintf(stderr,
                     "usage: fpgray-timing-check MESH RAYS DESIGN TRAVERSAL INTERSECT SYSFS_DIR [DEVICE]\n");
        return 2;
    }
    const std::string design = argv[3], sysfs = argv[6];
    const std::string device = argc == 8 ? argv[7] : "/dev/fpgray0";
    try {
        const fpgray::Mesh mesh = fpgray::load_mesh(argv[1]);
        const std::vector<fpgray::Ray> all = fpgex::wrapped_rays(fpgex::read_rays(argv[2]), 0);
        fpgray::Device card(device), model("emu:design=" + design);
        fpgray::Scene on_card = card.upload(mesh), in_model = model.upload(mesh);

        check(slurp(sysfs + "/design") == "traversal " + std::string(argv[4]) + "\nintersect " +
                                              argv[5] + "\nstatistics 1\n",
              "sysfs timing/design: table 5.1's " + design + " (" + argv[4] + " traversal, " +
                  argv[5] + " intersection instance(s), statistics)");
        // two batches: the counters add up, the statistics follow the last
        const size_t sizes[] = {std::min<size_t>(all.size(), 300), std::min<size_t>(all.size(), 1024)};
        for (size_t b = 0; b < 2; ++b) {
            const std::vector<fpgray::Ray> rays(all.begin(), all.begin() + long(sizes[b]));
            const std::string when = "batch " + std::to_string(b + 1) + " (" + std::to_string(rays.size()) +
                                     " rays)";
            const std::vector<fpgray::Hit> h1 = card.intersect(on_card, rays);
            const std::vector<fpgray::Hit> h2 = model.intersect(in_model, rays);
            check(h1.size() == h2.size() &&
                      std::memcmp(h1.data(), h2.data(), h1.size() * sizeof(fpgray::Hit)) == 0,
                  when + ": hits bit for bit");
            const std::vector<uint32_t> w1 = timing_words(card), w2 = timing_words(model);
            size_t differ = 0;
            for (size_t k = 0; k < w1.size(); ++k)
                if (w1[k] != w2[k]) {
                    std::printf("  word %zu: driver 0x%x, in-process 0x%x\n", FPG_REG_TM_BASE + k,
                                w1[k], w2[k]);
                    ++differ;
                }
            check(differ == 0, when + ": every timing register through the driver equals the "
                                      "in-process card's (last transfer " +
                                   std::to_string(at(w2, FPG_REG_TM_LAST_CYCLES)) + " cycles, hit rate " +
                                   centi(at(w2, FPG_REG_TM_HIT_AVG)).substr(0, 5) + "%)");
            check(at(w2, FPG_REG_TM_LAST_KD) >= 2 * (rays.size() - 1),
                  when + ": kdintersect no faster than FPGRayIF's input (2 cycles a ray)");
            check_sysfs(sysfs, w2, when);
        }
    } catch (const std::exception &e) {
        check(false, std::string("error: ") + e.what());
    }
    std::printf("fpgray-timing-check: %d failed\n", failures);
    return failures ? 1 : 0;
}
