# The library's own PLY and OFF readers against assimp (the oracle, a test
# dependency only) and against the OBJ scenes they are written from.
find_package(PkgConfig REQUIRED)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)

add_executable(test_mesh_readers test_mesh_readers.cpp)
target_compile_definitions(test_mesh_readers PRIVATE
  FPGRAY_SCENES_DIR="${FPGRAY_SCENES_DIR}"
  FPGRAY_FUZZ_FINDINGS_DIR="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/mesh_loader")
target_link_libraries(test_mesh_readers PRIVATE fpgray_mesh PkgConfig::ASSIMP GTest::gtest_main)
gtest_discover_tests(test_mesh_readers DISCOVERY_TIMEOUT 60 PROPERTIES LABELS mesh)
