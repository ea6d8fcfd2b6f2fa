find_package(GTest REQUIRED)
include(GoogleTest)

# Shared test helpers: the brute-force oracle, the comparator, ray
# generation, a test-only k-d tree and a rig that drives the card model.
add_library(fpgray_test_support STATIC
  support/brute_force.cpp
  support/compare.cpp
  support/rays.cpp
  support/median_tree.cpp
  support/card_rig.cpp)
target_include_directories(fpgray_test_support PUBLIC support)
target_compile_definitions(fpgray_test_support PUBLIC
  FPGRAY_SCENES_DIR="${FPGRAY_SCENES_DIR}")
target_link_libraries(fpgray_test_support PUBLIC fpgray_core fpgray_mesh GTest::gtest)

add_executable(test_core
  core/test_schedule.cpp
  core/test_protocol.cpp
  core/test_stream_chunks.cpp
  core/test_registers.cpp
  core/test_triangle.cpp
  core/test_kdintersect.cpp
  core/test_functions.cpp
  core/test_bad_input.cpp
  core/test_timing_units.cpp
  core/test_timing_scenes.cpp
  core/test_timing_ddr3.cpp
  core/test_workers.cpp
  core/test_timing_guard.cpp)
target_link_libraries(test_core PRIVATE fpgray_test_support GTest::gtest_main)
gtest_discover_tests(test_core DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)

# The test programs compile as unity builds (up to 8 sources a compiler run,
# the gtest and STL headers parsed once for them): half the CPU time of
# their build, which make test pays in the release, ASan and TSan trees.
# The library, the card model, the tools, the benchmarks and the support
# library compile file by file as always (the support library's objects
# must stay apart: the benchmarks take its oracles without its gtest-using
# card rig). Files whose file-local helpers share a name with another
# file's compile on their own.
set_target_properties(test_core PROPERTIES UNITY_BUILD ON)
set_source_files_properties(core/test_bad_input.cpp core/test_stream_chunks.cpp
  core/test_timing_ddr3.cpp core/test_timing_scenes.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

add_subdirectory(mesh)
add_subdirectory(soak)

# the fast kdintersect against the reference path, on the library's SAH
# trees of every mesh (so it links the library's scene compiler)
add_executable(test_kd_fast core/test_kd_fast.cpp)
target_link_libraries(test_kd_fast PRIVATE fpgray fpgray_test_support GTest::gtest_main)
gtest_discover_tests(test_kd_fast DISCOVERY_TIMEOUT 60 PROPERTIES LABELS core)

if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/api/CMakeLists.txt")
  add_subdirectory(api)
endif()

# make bench (not a test)
find_package(embree 3 REQUIRED)
add_executable(fpgray-bench bench/fpgray_bench.cpp support/embree_oracle.cpp
  ${PROJECT_SOURCE_DIR}/examples/common/plot.cpp)
target_include_directories(fpgray-bench PRIVATE ${PROJECT_SOURCE_DIR}/examples/common)
target_link_libraries(fpgray-bench PRIVATE fpgray fpgray_test_support embree)
set_target_properties(fpgray-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/bench)
# the fast kdintersect alone beside Embree (mk/kd.mk, the loop perf profiles)
add_executable(fpgray-kd-bench bench/kd_fast_bench.cpp support/embree_oracle.cpp)
target_link_libraries(fpgray-kd-bench PRIVATE fpgray fpgray_test_support embree)
set_target_properties(fpgray-kd-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/bench)

# data for the QEMU device's qtest (tests/qemu, emulator/qemu/fpgray-test.c)
add_executable(fpgray-qtest-data qemu/make_qtest_data.cpp)
target_link_libraries(fpgray-qtest-data PRIVATE fpgray fpgray_test_support)
set_target_properties(fpgray-qtest-data PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/qemu)
# its expected timing registers for design=: the in-process card, same rays
add_executable(fpgray-qtest-timing qemu/make_qtest_timing.cpp)
target_link_libraries(fpgray-qtest-timing PRIVATE fpgray_core)
set_target_properties(fpgray-qtest-timing PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/qemu)

# the driver's test program, run in the guest (tests/vm)
add_executable(fpgray-drvtest vm/drvtest/fpgray_drvtest.c)
target_include_directories(fpgray-drvtest PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(fpgray-drvtest PRIVATE Threads::Threads)
set_target_properties(fpgray-drvtest PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/vm)
# a timed card through the driver against the in-process card (mk/timing.mk)
if(FPGRAY_BUILD_EXAMPLES)
  add_executable(fpgray-timing-check vm/timing_check.cpp)
  target_link_libraries(fpgray-timing-check PRIVATE fpgray_examples_common)
  set_target_properties(fpgray-timing-check PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/vm)
endif()
add_executable(fpgray-stack-bench bench/fpgray_stack_bench.cpp support/embree_oracle.cpp)
target_link_libraries(fpgray-stack-bench PRIVATE fpgray fpgray_test_support embree)
set_target_properties(fpgray-stack-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/bench)
# make bench-dma: the card model's NOP pass-through on the host, without
# QEMU, beside memcpy (docs/performance.md section 3)
add_executable(fpgray-nop-bench bench/card_nop_bench.cpp)
target_link_libraries(fpgray-nop-bench PRIVATE fpgray_core)
set_target_properties(fpgray-nop-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/bench)
# make bench: the cycle model's own speed (docs/timing.md)
add_executable(fpgray-timing-bench bench/timing_bench.cpp)
target_include_directories(fpgray-timing-bench PRIVATE ${PROJECT_SOURCE_DIR}/emulator/core)
target_link_libraries(fpgray-timing-bench PRIVATE fpgray fpgray_test_support)
set_target_properties(fpgray-timing-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/bench)
# make bench: the SAH builder against Embree's high-quality build and the
# builder before issue 12 (docs/performance.md, section 4)
add_executable(fpgray-builder-bench bench/builder_bench.cpp api/reference_kdtree_builder.cpp
  support/embree_oracle.cpp ${PROJECT_SOURCE_DIR}/examples/explore/pbrt_scene.cpp)
target_compile_options(fpgray-builder-bench PRIVATE -ffp-contract=off -fno-fast-math)
target_include_directories(fpgray-builder-bench PRIVATE api ${PROJECT_SOURCE_DIR}/examples/explore)
target_link_libraries(fpgray-builder-bench PRIVATE fpgray fpgray_test_support embree)
set_target_properties(fpgray-builder-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/bench)
