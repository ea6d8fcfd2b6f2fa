// SPDX-License-Identifier: MIT
// Issue 14, "wrong answers without an error": each situation a renderer
// meets in its first week either gives the right answer or throws. The
// oracles are the scenes' own geometry (a quad at a known height answers
// t = its height), Embree, and the thesis' protocol.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/ioctl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "api_helpers.hpp"
#include "fpgray/FPGRay.h"
#include "fpgray/ioctl.h"

using namespace fpgtest;
using fpgray::Error;
using fpgray::ErrorCode;

namespace {

bool is_emu() { return test_device_name().rfind("emu", 0) == 0; }

// The error code fn throws, or fails the test if it does not throw.
ErrorCode thrown(const std::function<void()> &fn)
{
    try {
        fn();
    } catch (const Error &e) {
        return e.code();
    }
    ADD_FAILURE() << "no error";
    return ErrorCode::System;
}

// Many rays at a real mesh: a job that keeps the card busy for a while
// (under a sanitizer the card is ten times slower: fewer do).
std::vector<fpgray::Ray> many_rays(const MeshCase &c, size_t copies)
{
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__)
    copies = (copies + 7) / 8;
#endif
    auto base = to_api(c.bounce);
    std::vector<fpgray::Ray> rays;
    rays.reserve(base.size() * copies);
    for (size_t k = 0; k < copies; ++k)
        rays.insert(rays.end(), base.begin(), base.end());
    return rays;
}

// ---- 1. a queued job must not trace the scene that replaced its own ------

TEST(NoSilentWrongAnswers, QueuedJobAfterResetFailsInsteadOfTracingAnotherScene)
{
    const MeshCase &c = mesh_case("stanford-bunny.obj", 48);
    fpgray::Device dev(test_device_name());
    dev.reset();
    fpgray::Scene big = dev.upload(c.mesh);
    fpgray::Scene a = dev.upload(quad_at(3));
    // a long first job in small batches, so the reset and the uploads below
    // get the card between its batches while the job for A is still queued
    dev.set_batch_limit(2048);
    auto rays = many_rays(c, is_emu() ? 40 : 4);
    std::vector<fpgray::Hit> busy(rays.size());
    auto first = dev.submit_intersect(big, rays.data(), busy.data(), rays.size());
    std::vector<fpgray::Ray> ra = {ray_z(0.2f, 0.1f)};
    std::vector<fpgray::Hit> ha(1);
    auto job_a = dev.submit_intersect(a, ra.data(), ha.data(), 1);
    dev.reset();
    fpgray::Scene b0 = dev.upload(quad_at(5));
    fpgray::Scene b1 = dev.upload(quad_at(7));
    // (before the fix, A's job ran here, after B0 and B1 took the slots,
    // and answered B1's t = 7; now it fails whenever it runs)
    EXPECT_EQ(thrown([&] { job_a.get(); }), ErrorCode::SceneLost)
        << "A's job answered t=" << ha[0].t << " (B0 is at 5, B1 at 7)";
    try {
        first.get();  // lost in the middle: an error as well, never B0's hits
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), ErrorCode::SceneLost);
    }
    EXPECT_FLOAT_EQ(dev.intersect(b1, ra)[0].t, 7);
}

// ---- 2. a failed transfer leaves the card in a known state ---------------

TEST(NoSilentWrongAnswers, AfterATimeoutInARawTransferTheNextCallWorksOrThrows)
{
    if (!is_emu())
        GTEST_SKIP() << "needs the in-process card's fault injection";
    // the card hangs in the first transfer longer than 1500 blocks
    fpgray::Device dev("emu:fault_stall_after=1500");
    fpgray::Scene s = dev.upload(quad_at(4));
    std::vector<inIntersectRay> in(2000);
    std::vector<outIntersectRay> out(2000);
    for (uint32_t i = 0; i < 2000; ++i)
        in[i] = inIntersectRay{(s.slot() << FPG_RAYID_SLOT_SHIFT) | i, 0, 0, 0, 0, 0, 1, {100}};
    fpgray::Transfer t;
    t.command = FPG_CMD(FPG_OP_KDINT, 2000);
    t.arg = FPG_ARG_DEDICATED_SLOT;
    t.read_pattern = FPG_KDINT_IN;
    t.write_pattern = FPG_KDINT_OUT;
    t.src = in.data();
    t.dst = out.data();
    EXPECT_EQ(thrown([&] { dev.transfer(t); }), ErrorCode::Timeout);
    // the next call is either right (t = 4) or an error, never a miss
    try {
        auto h = dev.intersect(s, {ray_z(0.1f, 0.1f)});
        ASSERT_TRUE(h[0].hit()) << "t=" << h[0].t << " error=" << h[0].error;
        EXPECT_FLOAT_EQ(h[0].t, 4);
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), ErrorCode::SceneLost) << e.what();
    }
    // and the card works again for a new scene
    fpgray::Scene again = dev.upload(quad_at(6));
    EXPECT_FLOAT_EQ(dev.intersect(again, {ray_z(0.1f, 0.1f)})[0].t, 6);
}

TEST(NoSilentWrongAnswers, ThesisProcessFuncAfterATimeoutGivesTheRightData)
{
    if (!is_emu())
        GTEST_SKIP() << "needs the in-process card's fault injection";
    FPGRay hw("emu:fault_stall_after=1200");
    ASSERT_TRUE(hw.connected()) << hw.lastError();
    std::vector<int> big(4 * 3000, 7), out(4 * 3000);
    EXPECT_EQ(hw.processFunc(out.data(), big.data(), 3000, FPG_OP_NOP, 1, 1, 1), 1);
    EXPECT_NE(std::string(hw.lastError()).find("hung"), std::string::npos) << hw.lastError();
    std::vector<int> src(4 * 10), dst(4 * 10, -5);
    for (size_t i = 0; i < src.size(); ++i)
        src[i] = int(i) + 100;
    ASSERT_EQ(hw.processFunc(dst.data(), src.data(), 10, FPG_OP_INV, 1, 1, 1), 0) << hw.lastError();
    for (size_t i = 0; i < src.size(); ++i)
        ASSERT_EQ(dst[i], ~src[i]) << i;
}

// ---- 3. a reset the library did not do is noticed ------------------------

TEST(NoSilentWrongAnswers, AResetBehindTheLibrarysBackIsAnError)
{
    // in-process: the card is reset before transfer 3 (upload = LOAD +
    // CHGSCN), as the driver does after a timeout in another process;
    // through the driver: another open file resets it
    const std::string name = is_emu() ? "emu:fault_reset_at=3" : test_device_name();
    fpgray::Device dev(name);
    fpgray::Scene s = dev.upload(quad_at(4));
    if (!is_emu()) {
        const int fd = ::open(name.c_str(), O_RDWR | O_CLOEXEC);
        ASSERT_GE(fd, 0);
        ASSERT_EQ(::ioctl(fd, FPGRAY_IOC_RESET), 0);
        ::close(fd);
    }
    std::vector<fpgray::Hit> h;
    EXPECT_EQ(thrown([&] { h = dev.intersect(s, {ray_z(0, 0)}); }), ErrorCode::SceneLost)
        << "answered hit=" << (h.empty() ? -1 : h[0].hit())
        << " error=" << (h.empty() ? 0 : h[0].error);
    fpgray::Scene again = dev.upload(quad_at(6));
    EXPECT_FLOAT_EQ(dev.intersect(again, {ray_z(0, 0)})[0].t, 6);
}

TEST(NoSilentWrongAnswers, AResetDuringTheUploadIsNoticedAndTheUploadRepeated)
{
    // the card is reset before the upload's LOAD (transfer 1) or before its
    // CHGSCN (transfer 2): both transfers succeed on the reset card, so only
    // the reset counter read after a good transfer shows that the scene is
    // not there; the upload then runs once more and the rays find it
    if (!is_emu())
        GTEST_SKIP() << "the in-process card's fault injection";
    for (const char *at : {"1", "2"}) {
        fpgray::Device dev(std::string("emu:fault_reset_at=") + at + ",card=7" + at);
        fpgray::Scene s = dev.upload(quad_at(4));
        const std::vector<fpgray::Hit> h = dev.intersect(s, {ray_z(0, 0)});
        ASSERT_EQ(h.size(), 1u);
        EXPECT_TRUE(h[0].hit()) << "reset before transfer " << at << ": error " << h[0].error;
        EXPECT_FLOAT_EQ(h[0].t, 4) << "reset before transfer " << at;
        EXPECT_EQ(dev.info().resets, 1u) << "reset before transfer " << at;
    }
}

TEST(NoSilentWrongAnswers, TheDefaultBatchNeverOutlastsTheDriversTimeout)
{
    // thesis chapter 5: 0.8 .. 1.3 Mrays/s; the driver's default timeout is
    // 10 s: one transfer must take well under it on the slowest card
    fpgray::Device dev(test_device_name());
    EXPECT_LE(double(dev.batch_limit()) / 0.8e6, 10.0 / 4);
}

// ---- 4. card resources belong to the card --------------------------------

TEST(NoSilentWrongAnswers, TwoDevicesOnOneCardShareItsSlotsAndRam)
{
    fpgray::Device a(test_device_name()), b(test_device_name());
    a.reset();
    fpgray::Scene sa = a.upload(quad_at(3));
    fpgray::Scene sb = b.upload(quad_at(5));
    EXPECT_NE(sa.slot(), sb.slot());
    EXPECT_TRUE(sa.first_line() + sa.ram_lines() <= sb.first_line() ||
                sb.first_line() + sb.ram_lines() <= sa.first_line());
    EXPECT_FLOAT_EQ(a.intersect(sa, {ray_z(0, 0)})[0].t, 3);
    EXPECT_FLOAT_EQ(b.intersect(sb, {ray_z(0, 0)})[0].t, 5);
    // one card: a reset through one Device loses the other's scenes too
    a.reset();
    EXPECT_EQ(thrown([&] { b.intersect(sb, {ray_z(0, 0)}); }), ErrorCode::SceneLost);
}

// The thesis' scene of a mesh, loaded and selected with the thesis' calls.
void thesis_load(FPGRay &hw, const fpgray::CompiledScene &cs, int primbaseaddr)
{
    const int rootnodeIndex = primbaseaddr + int(cs.thesis_lines(0));
    const int primindicesbase = rootnodeIndex + int(cs.thesis_lines(1));
    auto prims = cs.thesis_block(0, uint32_t(primbaseaddr));
    auto nodes = cs.thesis_block(1, uint32_t(rootnodeIndex));
    auto indices = cs.thesis_block(2, uint32_t(primindicesbase));
    ASSERT_EQ(hw.loadScene(reinterpret_cast<int *>(prims.data()), int(cs.thesis_lines(0))), 0)
        << hw.lastError();
    ASSERT_EQ(hw.loadScene(reinterpret_cast<int *>(nodes.data()), int(cs.thesis_lines(1))), 0)
        << hw.lastError();
    ASSERT_EQ(hw.loadScene(reinterpret_cast<int *>(indices.data()), int(cs.thesis_lines(2))), 0)
        << hw.lastError();
    const fpgray::KdNode &root = cs.nodes()[0];
    ASSERT_EQ(hw.kdIntersectChgScn(cs.bounds_min()[0], cs.bounds_min()[1], cs.bounds_min()[2],
                                   cs.bounds_max()[0], cs.bounds_max()[1], cs.bounds_max()[2],
                                   rootnodeIndex, int(root.above_child), primbaseaddr, root.split,
                                   primindicesbase, int(root.flags)),
              0)
        << hw.lastError();
}

TEST(NoSilentWrongAnswers, AnFPGRayPerIntersectCallSeesTheSceneLoadedBefore)
{
    // the thesis' pbrt-fpgray snippet: the scene is loaded once, and every
    // Intersect call creates a new FPGRay
    const MeshCase &c = mesh_case("teapot.obj", 16);
    const fpgray::CompiledScene cs = fpgray::compile_scene(c.mesh);
    {
        FPGRay loader(test_device_name().c_str());
        ASSERT_EQ(loader.resetFPGA(false), 0) << loader.lastError();
        thesis_load(loader, cs, 1);
    }
    CompareStats st;
    for (size_t i = 0; i < c.primary.size(); i += 7) {
        FPGRay *hw = new FPGRay(test_device_name().c_str());
        const TestRay &r = c.primary[i];
        inIntersectRay in{0, r.o[0], r.o[1], r.o[2], r.d[0], r.d[1], r.d[2], {r.tmax}};
        outIntersectRay out{};
        ASSERT_EQ(hw->kdIntersect((int *)&out, (int *)&in, 1, 1), 0) << hw->lastError();
        delete hw;
        compare_one(c.mesh, r, Observed{out.intersected == 1, out.rtmix, out.primitiveid},
                    c.ref_primary[i], st, i);
    }
    EXPECT_TRUE(st.ok()) << st.summary();
    EXPECT_GT(st.hits, 0u);
}

TEST(NoSilentWrongAnswers, TheThesisApiCannotOverwriteADevicesScene)
{
    fpgray::Device dev(test_device_name());
    dev.reset();
    fpgray::Scene s = dev.upload(quad_at(3));
    ASSERT_EQ(s.slot(), 0u);
    FPGRay hw(test_device_name().c_str());
    ASSERT_TRUE(hw.connected());
    // its lines: refused with a reason, the scene keeps answering
    std::vector<int> src(4 * 5, 0);
    src[0] = int(s.first_line()) - 1;
    EXPECT_EQ(hw.loadScene(src.data(), 4), 1);
    EXPECT_NE(std::string(hw.lastError()).find("in use"), std::string::npos) << hw.lastError();
    // its slot (the thesis' calls configure slot 0): refused as well
    EXPECT_EQ(hw.kdIntersectChgScn(-1, -1, -1, 1, 1, 1, 900, 0, 901, 0, 902, 3), 1);
    EXPECT_NE(std::string(hw.lastError()).find("in use"), std::string::npos) << hw.lastError();
    EXPECT_FLOAT_EQ(dev.intersect(s, {ray_z(0, 0)})[0].t, 3);
}

// ---- 5. jobs release their scenes; a dropped job waits -------------------

TEST(NoSilentWrongAnswers, FinishedJobsDoNotHoldSceneSlots)
{
    fpgray::Device dev(test_device_name());
    dev.reset();
    std::vector<fpgray::Ray> rays = {ray_z(0, 0)};
    std::vector<fpgray::Hit> hits(1);
    std::vector<decltype(dev.submit_intersect(fpgray::Scene(), nullptr, nullptr, 0))> jobs;
    for (int i = 0; i < 20; ++i) {
        fpgray::Scene s = dev.upload(quad_at(float(i + 1)));
        jobs.push_back(dev.submit_intersect(s, rays.data(), hits.data(), 1));
        jobs.back().wait();
        EXPECT_FLOAT_EQ(hits[0].t, float(i + 1));
    }  // every Scene dropped, every job finished, the job handles kept
}

TEST(NoSilentWrongAnswers, ADroppedJobHandleWaitsForItsJob)
{
    const MeshCase &c = mesh_case("stanford-bunny.obj", 48);
    fpgray::Device dev(test_device_name());
    fpgray::Scene s = dev.upload(c.mesh);
    auto rays = many_rays(c, is_emu() ? 20 : 2);
    std::vector<fpgray::Hit> hits(rays.size());
    for (auto &h : hits)
        h.error = 0xdead;  // no answer yet
    {
        auto job = dev.submit_intersect(s, rays.data(), hits.data(), rays.size());
    }  // dropped: the caller may free the buffers now
    size_t unanswered = 0;
    for (const auto &h : hits)
        unanswered += h.error == 0xdead;
    EXPECT_EQ(unanswered, 0u);
}

// ---- 6. occlusion reports per-ray errors ---------------------------------

TEST(NoSilentWrongAnswers, OcclusionReportsRaysTheCardCouldNotProcess)
{
    fpgray::Device dev(test_device_name());
    fpgray::Scene s = dev.upload(quad_at(3));
    std::vector<fpgray::Ray> rays = {
        fpgray::Ray{{NAN, 0, 0}, {0, 0, 1}, INFINITY},
        fpgray::Ray{{0, 0, 0}, {0, 0, 0}, 5},
        fpgray::Ray{{0, 0, 0}, {0, 0, 1}, INFINITY},
        fpgray::Ray{{0, 0, 0}, {0, 0, 1}, 2},
    };
    auto occ = dev.occluded(s, rays);
    EXPECT_EQ(fpgray::occlusion_error(occ[0]), FPG_RAYERR_BAD_RAY);
    EXPECT_EQ(fpgray::occlusion_error(occ[1]), FPG_RAYERR_ZERO_DIR);
    EXPECT_EQ(occ[2], fpgray::kOccluded);
    EXPECT_EQ(occ[3], fpgray::kNotOccluded);
}

// ---- 7. mesh files: nothing dropped or invented silently -----------------

std::string write_temp(const std::string &name, const std::string &text)
{
    const std::string path = ::testing::TempDir() + "/" + name;
    std::ofstream(path) << text;
    return path;
}

std::string mesh_error(const std::string &path)
{
    try {
        fpgray::load_mesh(path);
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), ErrorCode::MeshFormat);
        return e.what();
    }
    ADD_FAILURE() << path << " loaded without an error";
    return "";
}

TEST(NoSilentWrongAnswers, ObjWithANanCoordinateIsRefused)
{
    const std::string why = mesh_error(write_temp("nan.obj", "v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n"));
    EXPECT_NE(why.find("line 3"), std::string::npos) << why;
    mesh_error(write_temp("inf.obj", "v 0 0 0\nv 1 0 0\nv 0 inf 0\nf 1 2 3\n"));
    mesh_error(write_temp("short.obj", "v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n"));
}

TEST(NoSilentWrongAnswers, ObjFacesWithTwoVerticesAndLinesArePointedOut)
{
    const std::string two = mesh_error(
        write_temp("two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n"));
    EXPECT_NE(two.find("line 5"), std::string::npos) << two;
    const std::string line = mesh_error(
        write_temp("line.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nl 1 2\n"));
    EXPECT_NE(line.find("line 5"), std::string::npos) << line;
    mesh_error(write_temp("point.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\np 1\n"));
}

TEST(NoSilentWrongAnswers, EveryPrimitiveNamesItsSourceMeshAndFace)
{
    const std::string path = write_temp(
        "parts.obj",
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
        "o floor\nf 1 2 3 4\nf 1 2 5\no wall\nf 2 3 5\nf 1 4 5 2 3\n");
    fpgray::Mesh m = fpgray::load_mesh(path);
    // fan triangulation: quad -> 2, triangle -> 1, triangle -> 1, pentagon -> 3
    ASSERT_EQ(m.triangle_count(), 7u);
    ASSERT_EQ(m.parts.size(), 2u);
    EXPECT_EQ(m.parts[0], "floor");
    EXPECT_EQ(m.parts[1], "wall");
    const uint32_t want_part[] = {0, 0, 0, 1, 1, 1, 1};
    const uint32_t want_face[] = {0, 0, 1, 0, 1, 1, 1};
    for (size_t t = 0; t < 7; ++t) {
        EXPECT_EQ(m.source(t).part, want_part[t]) << t;
        EXPECT_EQ(m.source(t).face, want_face[t]) << t;
    }
    // a hand-made mesh is one part, face = triangle
    fpgray::Mesh q = quad_at(1);
    EXPECT_EQ(q.source(1).part, 0u);
    EXPECT_EQ(q.source(1).face, 1u);
}

// ---- races and undefined behaviour ---------------------------------------

TEST(NoSilentWrongAnswers, TheCardsOutputBufferSizeIsHonoured)
{
    if (!is_emu())
        GTEST_SKIP() << "needs a small in-process output buffer";
    const MeshCase &c = mesh_case("stanford-bunny.obj", 48);
    fpgray::Device dev("emu:outbuf=1024");
    fpgray::Scene s = dev.upload(c.mesh);
    ASSERT_GT(c.primary.size(), 2000u);  // several output buffers' worth
    auto hits = dev.intersect(s, to_api(c.primary));
    CompareStats st = judge(c, c.primary, hits, c.ref_primary);
    EXPECT_TRUE(st.ok()) << st.summary();
    EXPECT_GT(st.hits, 100u);
}

TEST(NoSilentWrongAnswers, AnEmptyCompiledSceneIsRefused)
{
    fpgray::Device dev(test_device_name());
    EXPECT_EQ(thrown([&] { dev.upload(fpgray::CompiledScene()); }), ErrorCode::BadScene);
}

TEST(NoSilentWrongAnswers, AMovedFromDeviceThrowsInsteadOfCrashing)
{
    fpgray::Device a(test_device_name());
    fpgray::Device b(std::move(a));
    EXPECT_EQ(thrown([&] { a.info(); }), ErrorCode::InvalidArgument);
    EXPECT_EQ(thrown([&] { a.upload(quad_at(1)); }), ErrorCode::InvalidArgument);
    EXPECT_EQ(thrown([&] { a.reset(); }), ErrorCode::InvalidArgument);
    fpgray::Scene s = b.upload(quad_at(2));
    EXPECT_EQ(thrown([&] { a.intersect(s, {ray_z(0, 0)}); }), ErrorCode::InvalidArgument);
    EXPECT_FLOAT_EQ(b.intersect(s, {ray_z(0, 0)})[0].t, 2);
}

}  // namespace
