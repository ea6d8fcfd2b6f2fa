// SPDX-License-Identifier: MIT
// The example tools as a user runs them: fpgray-dump agrees with brute
// force, fpgray-synthbench passes on dumps of every shared mesh and fails on
// a corrupted one, fpgray-info without a card, and clear one-line errors.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>

#include "brute_force.hpp"
#include "compare.hpp"
#include "dump_io.hpp"
#include "scenes.hpp"

using namespace fpgtest;

namespace {

struct Result {
    int status;
    std::string out;
};

Result run(const std::string &cmd)
{
    Result r{-1, ""};
    FILE *p = popen((cmd + " 2>&1").c_str(), "r");
    if (!p)
        return r;
    std::array<char, 4096> buf;
    size_t n;
    while ((n = fread(buf.data(), 1, buf.size(), p)) > 0)
        r.out.append(buf.data(), n);
    const int st = pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

std::string tmpdir()
{
    char t[] = "/tmp/fpgray-tools-XXXXXX";
    return mkdtemp(t);
}

const char *camera_for(const std::string &name)
{
    if (name.find("cornell") != std::string::npos)
        return " --camera 278,273,-800,278,273,0,39";
    if (name.find("sponza") != std::string::npos)
        return " --inside";
    return "";
}

std::string make_dump(const std::string &name, int size)
{
    const std::string dir = tmpdir();
    Result r = run(std::string(FPGRAY_DUMP) + " --mesh " + scene_path(name) + " --out " + dir +
                   " --size " + std::to_string(size) + "x" + std::to_string(size) + camera_for(name));
    EXPECT_EQ(r.status, 0) << r.out;
    return dir;
}

class Dumps : public ::testing::TestWithParam<std::string> {};

TEST_P(Dumps, DumpReferenceAgreesWithBruteForce)
{
    const std::string dir = make_dump(GetParam(), 64);
    fpgray::Mesh mesh = fpgray::load_mesh(dir + "/mesh.bin");
    fpgray::Mesh orig = fpgray::load_mesh(scene_path(GetParam()));
    ASSERT_EQ(mesh.triangle_count(), orig.triangle_count());
    ASSERT_EQ(mesh.positions, orig.positions);
    for (const char *file : {"/primary.rays", "/secondary.rays"}) {
        fpgex::RayFile rf = fpgex::read_rays(dir + file);
        ASSERT_FALSE(rf.records.empty());
        // sampled rays: every 7th, against all triangles
        std::vector<TestRay> rays;
        std::vector<size_t> idx;
        for (size_t i = 0; i < rf.records.size(); i += 7) {
            const auto &r = rf.records[i];
            rays.push_back(TestRay{{r.org[0], r.org[1], r.org[2]}, {r.dir[0], r.dir[1], r.dir[2]}, r.tfar});
            idx.push_back(i);
        }
        auto ref = brute_force_nearest(mesh, rays);
        CompareStats st;
        for (size_t k = 0; k < rays.size(); ++k) {
            const auto &r = rf.records[idx[k]];
            compare_one(mesh, rays[k], Observed{r.prim != 0xffffffffu, r.t, r.prim}, ref[k], st, idx[k]);
        }
        EXPECT_TRUE(st.ok()) << file << ": " << st.summary();
        EXPECT_EQ(rf.kind, std::string(file) == "/primary.rays" ? 0u : 1u);
    }
}

TEST_P(Dumps, SynthbenchVerifiesEveryRay)
{
    const std::string dir = make_dump(GetParam(), 48);
    for (const char *file : {"/primary.rays", "/secondary.rays"}) {
        Result r = run(std::string(FPGRAY_SYNTHBENCH) + " --mesh " + dir + "/mesh.bin --rays " + dir +
                       file + " --sweep 1,7,64,1024 --batches 300 --ray-budget 20000 --runs 1 --csv " +
                       dir + "/s.csv --plot " + dir + "/s.png");
        EXPECT_EQ(r.status, 0) << r.out;
        EXPECT_NE(r.out.find(" 0 failed"), std::string::npos) << r.out;
        std::ifstream csv(dir + "/s.csv");
        std::string header, line;
        std::getline(csv, header);
        int rows = 0;
        while (std::getline(csv, line))
            ++rows;
        EXPECT_EQ(rows, 4);
        std::ifstream png(dir + "/s.png", std::ios::binary);
        char sig[8] = {};
        png.read(sig, 8);
        EXPECT_EQ(std::string(sig + 1, 3), "PNG");
    }
}

INSTANTIATE_TEST_SUITE_P(AllMeshes, Dumps, ::testing::ValuesIn(all_scene_names()),
                         [](const auto &p) { return scene_param_name(p.param); });

TEST(Tools, SynthbenchFailsOnACorruptedReferenceAndNamesTheRays)
{
    const std::string dir = make_dump("teapot.obj", 48);
    fpgex::RayFile rf = fpgex::read_rays(dir + "/primary.rays");
    int corrupted = 0;
    for (size_t i = 0; i < rf.records.size() && corrupted < 3; ++i)
        if (rf.records[i].prim != 0xffffffffu) {
            rf.records[i].t *= 1.5f;  // a wrong distance
            ++corrupted;
        }
    fpgex::write_rays(dir + "/bad.rays", rf);
    Result r = run(std::string(FPGRAY_SYNTHBENCH) + " --mesh " + dir + "/mesh.bin --rays " + dir +
                   "/bad.rays --sweep 64 --batches 2304 --ray-budget 0 --runs 1 --csv " + dir +
                   "/c.csv --plot " + dir + "/c.png");
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("FAILED ray "), std::string::npos) << r.out;
    EXPECT_EQ(r.out.find(" 0 failed"), std::string::npos) << r.out;
}

TEST(Tools, InfoWithoutACard)
{
    Result r = run(FPGRAY_INFO);
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("No FPGRay card found"), std::string::npos) << r.out;
    Result j = run(std::string(FPGRAY_INFO) + " --json");
    EXPECT_EQ(j.status, 0);
    EXPECT_NE(j.out.find("{\"cards\": []}"), std::string::npos) << j.out;
}

// one line on stderr, non-zero exit
void expect_clean_failure(const std::string &cmd, const std::string &says)
{
    Result r = run(cmd);
    EXPECT_NE(r.status, 0) << cmd;
    EXPECT_NE(r.out.find(says), std::string::npos) << cmd << "\n" << r.out;
    EXPECT_LE(std::count(r.out.begin(), r.out.end(), '\n'), 1) << cmd << "\n" << r.out;
}

TEST(Tools, BadInputGivesOneLineErrors)
{
    const std::string dir = tmpdir();
    {
        std::ofstream broken(dir + "/broken.obj");
        broken << "v 0 0 0\nv 1 0 0\nf 1 2 9\n";
        std::ofstream junk(dir + "/junk.rays");
        junk << "this is not a ray file";
    }
    const std::string synth = FPGRAY_SYNTHBENCH, dump = FPGRAY_DUMP, render = FPGRAY_RENDER;
    expect_clean_failure(dump + " --mesh /nonexistent.obj --out " + dir + "/d", "cannot open");
    expect_clean_failure(dump + " --mesh " + dir + "/broken.obj --out " + dir + "/d", "broken.obj");
    expect_clean_failure(dump + " --frobnicate", "unknown option");
    expect_clean_failure(synth + " --mesh /nonexistent.bin --rays x.rays", "cannot open");
    expect_clean_failure(synth + " --mesh " + scene_path("cornell_box.obj") + " --rays " + dir +
                             "/junk.rays", "not an RTRAYS1 file");
    const std::string good = make_dump("cornell_box.obj", 8);
    expect_clean_failure(synth + " --mesh " + good + "/mesh.bin --rays " + good +
                             "/primary.rays --device gpu0", "unknown device");
    expect_clean_failure(synth + " --mesh " + good + "/mesh.bin --rays " + good +
                             "/primary.rays --device /dev/fpgray7", "/dev/fpgray7");
    expect_clean_failure(render + " --mesh " + dir + "/broken.obj --quiet", "broken.obj");
    expect_clean_failure(render + " --device gpu0 --quiet --size 8x8", "unknown device");
    expect_clean_failure(std::string(FPGRAY_INFO) + " --bogus", "unknown option");
}

TEST(Tools, HelloRunsOnTheDefaultDevice)
{
    // the thesis' FPGRay() needs a card or an explicit FPGRAY_DEVICE: no
    // silent fallback (the in-process card where there is no card)
    Result r = run(std::string("FPGRAY_DEVICE=${FPGRAY_DEVICE:-$(test -e /dev/fpgray0 || echo emu)} ") +
                   FPGRAY_HELLO);
    EXPECT_EQ(r.status, 0) << r.out;
    EXPECT_NE(r.out.find("ray 100: hit triangle"), std::string::npos) << r.out;
}

}  // namespace
