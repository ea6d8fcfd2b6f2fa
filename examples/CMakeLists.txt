find_package(embree 3 REQUIRED)
find_package(PNG REQUIRED)

# pieces several examples share: PNG output, a progress bar, the tracers
add_library(fpgray_examples_common STATIC
  common/png_writer.cpp
  common/tracers.cpp)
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
