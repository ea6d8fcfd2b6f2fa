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
  # FPGRay() does not fall back to the in-process card: ask for it
  set_tests_properties(hello_thesis_prints_hits PROPERTIES LABELS examples ENVIRONMENT FPGRAY_DEVICE=emu
    PASS_REGULAR_EXPRESSION "0x19E5E7.*first_rays_rtmix_is_0\\.[0-9]+.*ray 100: hit triangle [0-9]+.*ray 101: hit triangle [0-9]+.*ray 102: miss.*ray 103: miss")
  add_test(NAME hello_modern_prints_hits COMMAND hello_modern)
  set_tests_properties(hello_modern_prints_hits PROPERTIES LABELS examples
    PASS_REGULAR_EXPRESSION "ray 0: hit triangle [0-9]+.*occluded 1.*ray 1: hit.*ray 2: miss, occluded 0.*ray 3: miss, occluded 0")
endif()

# fpgray-explore: design exploration on the card's clock (docs/timing.md)
add_executable(fpgray-explore explore/explore_main.cpp explore/pbrt_scene.cpp
  explore/render_threads.cpp)
target_include_directories(fpgray-explore PRIVATE explore)
target_link_libraries(fpgray-explore PRIVATE fpgray_examples_common)
set_target_properties(fpgray-explore PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/tools)
install(TARGETS fpgray-explore RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(FPGRAY_BUILD_TESTS)
  # a dump of the teapot, two designs x two batch sizes: the CSV has the
  # issue's columns and a row per point, the plots exist; bad input fails
  set(_ex ${CMAKE_CURRENT_BINARY_DIR}/test-out/explore)
  add_test(NAME explore_writes_csv_and_plots
    COMMAND sh -c "rm -rf ${_ex} && mkdir -p ${_ex}/.. && $<TARGET_FILE:fpgray-dump> --mesh ${FPGRAY_SCENES_DIR}/teapot.obj --size 32x32 --out ${_ex} >/dev/null && $<TARGET_FILE:fpgray-explore> --mesh ${_ex}/mesh.bin --rays ${_ex}/secondary.rays --designs '1I;custom,traversal=2,cache=64' --sweep 1,64 --batches 3 --csv ${_ex}/x.csv --plot ${_ex}/x.png --ray 5 > ${_ex}/out.txt && head -1 ${_ex}/x.csv | grep -q '^design,rays_per_batch,krays_per_s_kdintersect,krays_per_s_with_pcie,hit_rate_pct,avg_latency_cycles' && test $(wc -l < ${_ex}/x.csv) -eq 5 && test -s ${_ex}/x.png && test -s ${_ex}/x-pcie.png && test -s ${_ex}/x-hit.png && grep -q 'rays/s on one core' ${_ex}/out.txt && grep -Eq '^1I +[0-9]+ +[0-9]+ ' ${_ex}/out.txt")
  add_test(NAME explore_rejects_bad_input
    COMMAND sh -c "! $<TARGET_FILE:fpgray-explore> --mesh ${FPGRAY_SCENES_DIR}/teapot.obj --rays /nonexistent.rays 2>/dev/null && ! $<TARGET_FILE:fpgray-explore> --mesh ${FPGRAY_SCENES_DIR}/teapot.obj 2>/dev/null && ! $<TARGET_FILE:fpgray-explore> --mesh /nonexistent.pbrt --rays x 2>/dev/null && ! $<TARGET_FILE:fpgray-explore> --mesh x --rays y --sweep 0 2>/dev/null")
  # every point on a fresh card: the same design twice gives the same row
  # (the library hands every Device of one spec the same in-process card;
  # without explore's reset the second point went on from the first's DRAM
  # state and differed)
  add_test(NAME explore_points_start_from_a_fresh_card
    COMMAND sh -c "rm -rf ${_ex}-fresh && mkdir -p ${_ex}-fresh && $<TARGET_FILE:fpgray-dump> --mesh ${FPGRAY_SCENES_DIR}/teapot.obj --size 32x32 --out ${_ex}-fresh >/dev/null && $<TARGET_FILE:fpgray-explore> --mesh ${_ex}-fresh/mesh.bin --rays ${_ex}-fresh/secondary.rays --designs '1ILs;1ILs' --sweep 64 --batches 20 --quiet --csv ${_ex}-fresh/d.csv >/dev/null && test $(wc -l < ${_ex}-fresh/d.csv) -eq 3 && test \"$(sed -n 2p ${_ex}-fresh/d.csv)\" = \"$(sed -n 3p ${_ex}-fresh/d.csv)\"")
  # --render-threads: one tile keeps the dump's order (the same CSV as
  # without it), two tiles under two threads change it, no tiles.txt or a
  # broken one is refused
  add_test(NAME explore_orders_the_rays_as_render_threads
    COMMAND sh -c "d=${_ex}-rt && rm -rf $d && mkdir -p $d && $<TARGET_FILE:fpgray-dump> --mesh ${FPGRAY_SCENES_DIR}/teapot.obj --size 32x32 --out $d >/dev/null && x=\"$<TARGET_FILE:fpgray-explore> --mesh $d/mesh.bin --rays $d/secondary.rays --designs 1ILs --sweep 64 --batches 20 --quiet\" && $x --csv $d/plain.csv >/dev/null && printf '0 0 0 0 16 16\\n' > $d/one.txt && $x --render-threads 2 --tiles $d/one.txt --csv $d/one.csv >/dev/null && cmp -s $d/plain.csv $d/one.csv && printf '0 0 0 0 16 16\\n100 0 16 0 32 16\\n' > $d/tiles.txt && $x --render-threads 2 --csv $d/two.csv >/dev/null && ! cmp -s $d/plain.csv $d/two.csv && ! $x --render-threads 2 --tiles $d/none.txt >/dev/null 2>&1 && printf '0 0 0 0 16\\n' > $d/bad.txt && $x --render-threads 2 --tiles $d/bad.txt 2>&1 | grep -q 'bad.txt:1: expected six numbers'")
  # the hit-rate readings: one batch gives one reading, the last one, so
  # mean = p10 = p90 = the last reading, and the last-2048-rays kr/s is the
  # every-batch one; over 50 batches p10 <= mean <= p90
  add_test(NAME explore_hit_rate_readings
    COMMAND sh -c "d=${_ex}-hit && rm -rf $d && mkdir -p $d && $<TARGET_FILE:fpgray-dump> --mesh ${FPGRAY_SCENES_DIR}/teapot.obj --size 32x32 --out $d >/dev/null && x=\"$<TARGET_FILE:fpgray-explore> --mesh $d/mesh.bin --rays $d/secondary.rays --designs 1Is --sweep 8,64 --quiet\" && $x --batches 1 --csv $d/one.csv >/dev/null && $x --batches 50 --csv $d/many.csv >/dev/null && awk -F, 'NR == 1 { if ($5 != \"hit_rate_pct\" || $11 != \"hit_rate_mean_pct\" || $12 != \"hit_rate_p10_pct\" || $13 != \"hit_rate_p90_pct\" || $14 != \"krays_per_s_kdintersect_last_2048\") exit 1 } NR > 1 { n++; if ($11 != $5 || $12 != $5 || $13 != $5 || $14 != $3) exit 1 } END { exit n != 2 }' $d/one.csv && awk -F, 'NR > 1 { n++; if (!($12 <= $11 && $11 <= $13 && $12 >= 0 && $13 <= 100 && $13 > $12)) exit 1 } END { exit n != 2 }' $d/many.csv")
  set_tests_properties(explore_writes_csv_and_plots explore_rejects_bad_input
    explore_points_start_from_a_fresh_card explore_orders_the_rays_as_render_threads
    explore_hit_rate_readings
    PROPERTIES LABELS examples)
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
  # the render-thread order of a dump's rays, against orders worked by hand
  add_executable(test_render_threads ${PROJECT_SOURCE_DIR}/tests/examples/test_render_threads.cpp
    explore/render_threads.cpp)
  target_include_directories(test_render_threads PRIVATE explore)
  target_link_libraries(test_render_threads PRIVATE GTest::gtest_main)
  gtest_discover_tests(test_render_threads DISCOVERY_TIMEOUT 60 PROPERTIES LABELS examples)
  # the gnuplot charts, read back from their SVG
  add_executable(test_plot ${PROJECT_SOURCE_DIR}/tests/examples/test_plot.cpp)
  target_link_libraries(test_plot PRIVATE fpgray_examples_common GTest::gtest_main)
  gtest_discover_tests(test_plot DISCOVERY_TIMEOUT 60 PROPERTIES LABELS examples)
endif()

# pbrt-v3 as a client of the card: its dump checker (pbrt: make pbrt)
add_subdirectory(pbrt-v3)
