# libfpgray. fpgray_mesh is split out so that the card model's tests can
# read meshes without linking the whole library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(TINYOBJ REQUIRED IMPORTED_TARGET tinyobjloader)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)

add_library(fpgray_mesh STATIC src/mesh_io.cpp src/error.cpp)
target_include_directories(fpgray_mesh PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
target_link_libraries(fpgray_mesh PRIVATE PkgConfig::TINYOBJ PkgConfig::ASSIMP)
