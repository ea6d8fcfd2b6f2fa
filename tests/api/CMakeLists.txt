find_package(embree 3 REQUIRED)

# the suites where threads meet: ThreadSanitizer runs these alone
# (test_api_tsan below; mk/api-sanitizers.mk's name filter also takes
# CardResources' thesis-API cases)
set(API_THREAD_SUITES
  test_thesis_api.cpp
  test_api_robustness.cpp
  test_no_silent_wrong_answers.cpp
  test_device_group.cpp
  test_card_resources.cpp)
# the unity builds of both (tests/CMakeLists.txt): this file's helpers share
# a name with another file's
set_source_files_properties(test_device_group.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)

add_executable(test_api
  test_builder.cpp
  test_device_vs_embree.cpp
  test_batches.cpp
  test_timing_api.cpp
  ${API_THREAD_SUITES}
  ../support/embree_oracle.cpp)
target_link_libraries(test_api PRIVATE fpgray fpgray_test_support embree GTest::gtest_main)
set_target_properties(test_api PROPERTIES UNITY_BUILD ON)
gtest_discover_tests(test_api DISCOVERY_TIMEOUT 60 PROPERTIES LABELS api)

# only the thread suites' files, so that the TSan tree compiles no others
if(FPGRAY_TSAN)
  add_executable(test_api_tsan ${API_THREAD_SUITES} ../support/embree_oracle.cpp)
  target_link_libraries(test_api_tsan PRIVATE fpgray fpgray_test_support embree GTest::gtest_main)
  set_target_properties(test_api_tsan PROPERTIES UNITY_BUILD ON)
  gtest_discover_tests(test_api_tsan DISCOVERY_TIMEOUT 60 PROPERTIES LABELS api)
endif()

# Build a small outside program against an installed copy, with pkg-config
# and with find_package(FPGRay), shared and static.
add_test(NAME install_consumers
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/../install/check_install.sh
          ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/../install)
set_tests_properties(install_consumers PROPERTIES LABELS api)

# The fast SAH builder against the builder before issue 12, compiled here as
# the oracle (issue 12, target 4). The large pbrt-v3 scenes make it long.
add_executable(test_builder_identity
  test_builder_identity.cpp
  test_edge_sort.cpp
  reference_kdtree_builder.cpp
  ${PROJECT_SOURCE_DIR}/examples/explore/pbrt_scene.cpp)
target_compile_options(test_builder_identity PRIVATE -ffp-contract=off -fno-fast-math)
target_include_directories(test_builder_identity PRIVATE ${PROJECT_SOURCE_DIR}/examples/explore)
target_link_libraries(test_builder_identity PRIVATE fpgray fpgray_test_support GTest::gtest_main)
set_target_properties(test_builder_identity PROPERTIES UNITY_BUILD ON)
gtest_discover_tests(test_builder_identity DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS "api;builder" TIMEOUT 1200)

# make bench-multi (not a test): a device group against one card, issue 12
# target 5 (mk/multi.mk)
add_executable(fpgray-multi-bench ../bench/multi_bench.cpp ../support/embree_oracle.cpp)
target_link_libraries(fpgray-multi-bench PRIVATE fpgray fpgray_test_support embree)
set_target_properties(fpgray-multi-bench PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests/bench)

# make bench-lib (not a test): pipelined batches against serial ones,
# issue 14 (c) (mk/lib.mk)
add_executable(fpgray-pipeline-bench pipeline_bench.cpp)
target_link_libraries(fpgray-pipeline-bench PRIVATE fpgray fpgray_test_support)
target_include_directories(fpgray-pipeline-bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/bench)
set_target_properties(fpgray-pipeline-bench PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests/bench)

# the modern API's headers alone (no hw.h in this program): issue 14 (b)
add_executable(test_public_headers test_public_headers.cpp)
target_link_libraries(test_public_headers PRIVATE fpgray GTest::gtest_main)
gtest_discover_tests(test_public_headers DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "api")
