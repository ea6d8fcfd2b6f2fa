find_package(embree 3 REQUIRED)
find_package(PNG REQUIRED)
find_package(PkgConfig REQUIRED)
include(GoogleTest)

# pieces several examples share: PNG output, a progress bar, the tracers
add_library(fpgray_examples_common STATIC
  common/png_writer.cpp
  common/tracers.cpp
  common/dump_io.cpp
  common/verify.cpp
  common/plot.cpp)
target_include_directories(fpgray_examples_common PUBLIC common)
target_link_libraries(fpgray_examples_common PUBLIC fpgray embree PNG::PNG)

add_executable(fpgray-render render/render_main.cpp render/path_tracer.cpp)
target_include_directories(fpgray-render PRIVATE render)
target_compile_definitions(fpgray-render PRIVATE FPGRAY_SCENES_DIR="${FPGRAY_SCENES_DIR}")
target_link_libraries(fpgray-render PRIVATE fpgray_examples_common)
set_target_properties(fpgray-render PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/render)

if(FPGRAY_BUILD_TESTS)
  # the same seed and settings give the same image on both backends, up to
  # the few paths where pbrt's and Embree's triangle tests disagree
  add_test(NAME render_backends_agree
    COMMAND fpgray-render --compare --size 96x96 --spp 4 --quiet
            --out ${CMAKE_CURRENT_BINARY_DIR}/test-out/render.png --max-diff 0.002)
  add_test(NAME render_rejects_bad_input
    COMMAND ${CMAKE_COMMAND} -E env sh -c
      "! $<TARGET_FILE:fpgray-render> --mesh /nonexistent.obj --quiet 2> err.txt && grep -q 'cannot open' err.txt && ! $<TARGET_FILE:fpgray-render> --spp x 2>/dev/null && ! $<TARGET_FILE:fpgray-render> --device gpu0 --quiet 2>/dev/null")
  set_tests_properties(render_backends_agree render_rejects_bad_input PROPERTIES LABELS examples)
endif()

foreach(hello hello_thesis hello_modern)
  add_executable(${hello} hello/${hello}.cpp)
  target_compile_definitions(${hello} PRIVATE FPGRAY_SCENES_DIR="${FPGRAY_SCENES_DIR}")
  target_link_libraries(${hello} PRIVATE fpgray)
  set_target_properties(${hello} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/hello)
endforeach()
if(FPGRAY_BUILD_TESTS)
  # the two rays aimed at the bunny hit, the one past it and the one away miss
  add_test(NAME hello_thesis_prints_hits COMMAND hello_thesis)
  set_tests_properties(hello_thesis_prints_hits PROPERTIES LABELS examples
    PASS_REGULAR_EXPRESSION "0x19E5E7.*first_rays_rtmix_is_0\\.[0-9]+.*ray 100: hit triangle [0-9]+.*ray 101: hit triangle [0-9]+.*ray 102: miss.*ray 103: miss")
  add_test(NAME hello_modern_prints_hits COMMAND hello_modern)
  set_tests_properties(hello_modern_prints_hits PROPERTIES LABELS examples
    PASS_REGULAR_EXPRESSION "ray 0: hit triangle [0-9]+.*occluded 1.*ray 1: hit.*ray 2: miss, occluded 0.*ray 3: miss, occluded 0")
endif()

pkg_check_modules(LIBPCI REQUIRED IMPORTED_TARGET libpci)
add_executable(fpgray-dump dump/dump_main.cpp)
add_executable(fpgray-synthbench synthbench/synthbench_main.cpp)
add_executable(fpgray-info info/info_main.cpp)
foreach(tool fpgray-dump fpgray-synthbench)
  target_link_libraries(${tool} PRIVATE fpgray_examples_common)
endforeach()
target_include_directories(fpgray-info PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(fpgray-info PRIVATE PkgConfig::LIBPCI)
set_target_properties(fpgray-dump fpgray-synthbench fpgray-info PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tools)
install(TARGETS fpgray-render fpgray-dump fpgray-synthbench fpgray-info
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

if(FPGRAY_BUILD_TESTS)
  find_package(GTest REQUIRED)
  add_executable(test_tools ${PROJECT_SOURCE_DIR}/tests/examples/test_tools.cpp)
  target_compile_definitions(test_tools PRIVATE
    FPGRAY_DUMP="$<TARGET_FILE:fpgray-dump>"
    FPGRAY_SYNTHBENCH="$<TARGET_FILE:fpgray-synthbench>"
    FPGRAY_INFO="$<TARGET_FILE:fpgray-info>"
    FPGRAY_RENDER="$<TARGET_FILE:fpgray-render>"
    FPGRAY_HELLO="$<TARGET_FILE:hello_thesis>")
  target_include_directories(test_tools PRIVATE common)
  target_link_libraries(test_tools PRIVATE fpgray_test_support fpgray_examples_common GTest::gtest_main)
  add_dependencies(test_tools fpgray-dump fpgray-synthbench fpgray-info fpgray-render hello_thesis)
  gtest_discover_tests(test_tools DISCOVERY_TIMEOUT 60 PROPERTIES LABELS examples)
  # the gnuplot charts, read back from their SVG
  add_executable(test_plot ${PROJECT_SOURCE_DIR}/tests/examples/test_plot.cpp)
  target_link_libraries(test_plot PRIVATE fpgray_examples_common GTest::gtest_main)
  gtest_discover_tests(test_plot DISCOVERY_TIMEOUT 60 PROPERTIES LABELS examples)
endif()
