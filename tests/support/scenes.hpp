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

// A GoogleTest parameter name for a scene file: "stanford-bunny.obj" ->
// "stanford_bunny".
inline std::string scene_param_name(const std::string &file)
{
    std::string s = file.substr(0, file.find('.'));
    for (char &ch : s)
        if (!((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9')))
            ch = '_';
    return s;
}

}  // namespace fpgtest

#endif
