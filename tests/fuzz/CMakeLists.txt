# libFuzzer targets (tests/fuzz/README.md). A project of its own, built with
# clang by tests/fuzz/run-fuzz.sh: the whole of fpgray is added below with
# ASan+UBSan (FPGRAY_SANITIZE) and libFuzzer's coverage instrumentation, so
# the targets exercise exactly the code the library ships.
cmake_minimum_required(VERSION 3.18)
project(FPGRayFuzz C CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (-fsanitize=fuzzer)")
endif()
get_filename_component(FPGRAY_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)
set(FPGRAY_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(FPGRAY_BUILD_EXAMPLES OFF CACHE BOOL "" FORCE)
set(FPGRAY_SANITIZE ON CACHE BOOL "" FORCE)
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                    -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_link_options(-fsanitize=address,undefined)
add_subdirectory("${FPGRAY_ROOT}" fpgray)

foreach(t card kdintersect scene_compiler mesh_loader)
  add_executable(fuzz_${t} fuzz_${t}.cpp)
  target_include_directories(fuzz_${t} PRIVATE "${FPGRAY_ROOT}/emulator/core")
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_card PRIVATE fpgray_core)
target_link_libraries(fuzz_kdintersect PRIVATE fpgray_core)
target_link_libraries(fuzz_scene_compiler PRIVATE fpgray_static)
target_link_libraries(fuzz_mesh_loader PRIVATE fpgray_static)

# seed corpora from the real scenes, made at run time
add_executable(fpgray-fuzz-seeds make_seeds.cpp)
target_link_libraries(fpgray-fuzz-seeds PRIVATE fpgray_static)
