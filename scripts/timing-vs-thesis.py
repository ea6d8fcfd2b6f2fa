#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
# docs/timing.md's validation tables: fpgray-explore's CSVs of
# make validate-timing-pbrt (DIR/{bathroom,coffee-splash}-{64,1024}.csv)
# beside the thesis' own figures (5.2, 5.3.1, 5.3.2), as Markdown, with the
# count of figures within the bounds (25 % for throughput, 10
# points for hit rates). The hit rate is compared twice: the register's
# reading after the last batch (what the thesis read, once) and the mean
# of the readings after every batch past the first tenth, with the 10th to
# 90th percentile of those readings beside it; kdintersect's throughput
# likewise over every batch and over the last 2048 rays.
# usage: scripts/timing-vs-thesis.py DIR
import csv
import sys

SCENES = [("bathroom", "bathroom"), ("coffee", "coffee-splash")]
# thesis 5.3.2: kr/s of kdintersect alone and "kr/s (software)" (with PCIe)
KDINT = {("bathroom", "1ILs", 64): 341.0, ("bathroom", "1ILs", 1024): 474.3,
         ("bathroom", "2Is", 64): 550.2, ("bathroom", "2Is", 1024): 892.8,
         ("coffee", "1ILs", 64): 410.2, ("coffee", "1ILs", 1024): 607.6,
         ("coffee", "2Is", 64): 646.9, ("coffee", "2Is", 1024): 1132.0}
PCIE = {("bathroom", "1ILs", 64): 319.5, ("bathroom", "1ILs", 1024): 496.6,
        ("bathroom", "2Is", 64): 425.1, ("bathroom", "2Is", 1024): 889.8,
        ("coffee", "1ILs", 64): 367.0, ("coffee", "1ILs", 1024): 604.9,
        ("coffee", "2Is", 64): 479.5, ("coffee", "2Is", 1024): 1110.9}
# thesis 5.3.1: mean hit rate of the fetchers over their last 2048 requests
HIT = {}
for scene, rates in (("bathroom", (22, 27, 27, 38, 37, 49, 31, 42)),
                     ("coffee", (59, 35, 48, 46, 59, 56, 53, 49))):
    for k, design in enumerate(("1Is", "1ILs", "1IXLs", "2Is")):
        HIT[(scene, design, 64)] = rates[2 * k]
        HIT[(scene, design, 1024)] = rates[2 * k + 1]
BEST = {"bathroom": 1089.3, "coffee": 1359.2}  # 5.2, highest FPGRay kr/s


def load(d):
    rows = {}
    for scene, f in SCENES:
        for b in (64, 1024):
            with open("%s/%s-%d.csv" % (d, f, b)) as fh:
                for r in csv.DictReader(fh):
                    rows[(scene, r["design"], int(r["rays_per_batch"]))] = r
    return rows


def main():
    rows = load(sys.argv[1])
    val = lambda k, col: float(rows[k][col])

    # kdintersect alone: over every batch, and over the last batches that
    # hold the last 2048 rays (what the thesis' registers averaged)
    print("#### Throughput, kdintersect alone (thesis 5.3.2, kr/s)\n\n"
          "| scene | design | r/b | thesis | model, every batch | diff | model, last 2048 rays "
          "| diff |\n|---|---|---:|---:|---:|---:|---:|---:|")
    ok = ok_last = 0
    for k, t in KDINT.items():
        m, ml = val(k, "krays_per_s_kdintersect"), val(k, "krays_per_s_kdintersect_last_2048")
        ok += abs(m / t - 1) <= 0.25
        ok_last += abs(ml / t - 1) <= 0.25
        print("| %s | %s | %d | %.1f | %.1f | %+.0f%% | %.1f | %+.0f%% |"
              % (k[0], k[1], k[2], t, m, 100 * (m / t - 1), ml, 100 * (ml / t - 1)))
    print("\nWithin 25%%: %d of %d (every batch), %d of %d (last 2048 rays).\n"
          % (ok, len(KDINT), ok_last, len(KDINT)))
    print("#### Throughput with the PCIe interface (thesis 5.3.2 \"kr/s (software)\", every "
          "batch)\n\n| scene | design | r/b | thesis | model | diff |\n|---|---|---:|---:|---:|---:|")
    ok = 0
    for k, t in PCIE.items():
        m = val(k, "krays_per_s_with_pcie")
        ok += abs(m / t - 1) <= 0.25
        print("| %s | %s | %d | %.1f | %.1f | %+.0f%% |" % (k[0], k[1], k[2], t, m,
                                                           100 * (m / t - 1)))
    print("\nWithin 25%%: %d of %d.\n" % (ok, len(PCIE)))

    print("#### Hit rates (thesis 5.3.1, %)\n")
    print("| scene | design | r/b | thesis | model, last reading | diff | model, mean reading "
          "(p10-p90) | diff |\n|---|---|---:|---:|---:|---:|---:|---:|")
    ok_last = ok_mean = inside = 0
    for k, t in HIT.items():
        last, mean = val(k, "hit_rate_pct"), val(k, "hit_rate_mean_pct")
        p10, p90 = val(k, "hit_rate_p10_pct"), val(k, "hit_rate_p90_pct")
        ok_last += abs(last - t) <= 10
        ok_mean += abs(mean - t) <= 10
        inside += p10 <= t <= p90
        print("| %s | %s | %d | %d | %.1f | %+.1f | %.1f (%.1f-%.1f) | %+.1f |"
              % (k[0], k[1], k[2], t, last, last - t, mean, p10, p90, mean - t))
    print("\nWithin 10 points: %d of %d (last reading), %d of %d (mean reading); the "
          "thesis' figure inside the model's p10-p90 band: %d of %d.\n"
          % (ok_last, len(HIT), ok_mean, len(HIT), inside, len(HIT)))

    print("#### Hardware against software (thesis 5.2, highest kr/s with PCIe)\n")
    print("| scene | thesis FPGRay | model best (design, r/b) | diff |\n|---|---:|---:|---:|")
    for scene, t in BEST.items():
        best = max((k for k in rows if k[0] == scene),
                   key=lambda k: val(k, "krays_per_s_with_pcie"))
        m = val(best, "krays_per_s_with_pcie")
        print("| %s | %.1f | %.1f (%s at %d) | %+.0f%% |" % (scene, t, m, best[1], best[2],
                                                           100 * (m / t - 1)))

    print("\n#### Trends (thesis 5.2, at 1024 rays per batch)\n")
    print("| trend | thesis | bathroom | coffee |\n|---|---|---:|---:|")
    gain = lambda s, a, b, col, ba=1024, bb=1024: 100 * (val((s, b, bb), col) /
                                                         val((s, a, ba), col) - 1)
    pc = "krays_per_s_with_pcie"
    for name, thesis, args in (
            ("second traversal instance, same entries (1ILs -> 2Is), with PCIe", "+79..85%",
             ("1ILs", "2Is", pc)),
            ("four times the cache entries (1I -> 1IXLs), with PCIe", "+25..47%",
             ("1Is", "1IXLs", pc)),
            ("three times the stacks (1ILs -> 1ILSLs), with PCIe", "~0%",
             ("1ILs", "1ILSLs", pc)),
            ("64 -> 1024 rays/batch, 1ILs, kdintersect alone", "+39% / +48%",
             ("1ILs", "1ILs", "krays_per_s_kdintersect", 64, 1024))):
        print("| %s | %s | %+.0f%% | %+.0f%% |" % (name, thesis, gain("bathroom", *args),
                                                  gain("coffee", *args)))


main()
