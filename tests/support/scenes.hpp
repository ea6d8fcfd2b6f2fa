// SPDX-License-Identifier: MIT
// Where the shared test meshes are (../shared/scenes beside the checkout).
#ifndef FPGRAY_TEST_SCENES_HPP
#define FPGRAY_TEST_SCENES_HPP

#include <string>
#include <vector>

namespace fpgtest {

inline std::string scenes_dir() { return FPGRAY_SCENES_DIR; }
inline std::string scene_path(const std::string &name) { return scenes_dir() + "/" + name; }

// Every mesh in shared/scenes, smallest first.
inline std::vector<std::string> all_scene_names()
{
    return {"cornell_box.obj", "teapot.obj", "stanford-bunny.obj", "sponza-dabrovic.obj"};
}

}  // namespace fpgtest

#endif
