# User-space parts of FPGRay: the card model, libfpgray, tests, examples.
# The kernel module (driver/) and QEMU (emulator/qemu/) have their own
# builds, driven by the top-level Makefile.
cmake_minimum_required(VERSION 3.18)
project(FPGRay VERSION 1.0.0 LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(FPGRAY_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(FPGRAY_TSAN "Build with ThreadSanitizer" OFF)
option(FPGRAY_BUILD_TESTS "Build the GoogleTest suites" ON)
option(FPGRAY_BUILD_EXAMPLES "Build the examples" ON)
# the meshes the tests and the programs' defaults read: ../shared/scenes,
# or on a clone without it the default scenes (cmake/default-scenes.cmake)
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/../shared/scenes")
  set(_scenes "${CMAKE_CURRENT_SOURCE_DIR}/../shared/scenes")
else()
  set(_scenes "${PROJECT_BINARY_DIR}/scenes")
endif()
set(FPGRAY_SCENES_DIR "${_scenes}" CACHE PATH "Directory with the test meshes")

add_compile_options(-Wall -Wextra -Wshadow)
# the sanitizer builds keep line tables only (-g1, after the build type's
# -g: the last one counts): the reports' stack traces need nothing more,
# and full debug info is a third of these builds' compile time
if(FPGRAY_SANITIZE OR FPGRAY_TSAN)
  add_compile_options(-g1)
endif()
if(FPGRAY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FPGRAY_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

include(GNUInstallDirs)
find_package(Threads REQUIRED)

add_subdirectory(emulator/core)
add_subdirectory(api)
if(FPGRAY_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
include(cmake/default-scenes.cmake)
if(FPGRAY_BUILD_EXAMPLES AND EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/examples/CMakeLists.txt")
  add_subdirectory(examples)
endif()
