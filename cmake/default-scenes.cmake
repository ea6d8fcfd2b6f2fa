# The default scenes without ../shared (a bare clone, the Debian package):
# ${PROJECT_BINARY_DIR}/scenes holds the Cornell box written by
# scripts/cornell-box.sh and a link to glmark2-data's Stanford bunny. It is
# made on every build, so README's examples can name it with or without
# ../shared; FPGRAY_SCENES_DIR (the programs' compiled-in default) points
# here only when ../shared/scenes is missing.
set(FPGRAY_DEFAULT_SCENES_DIR "${PROJECT_BINARY_DIR}/scenes")
option(FPGRAY_DEFAULT_SCENES "Make the default scenes in the build tree" ON)
if(NOT FPGRAY_DEFAULT_SCENES)
  return()
endif()
add_custom_command(
  OUTPUT ${FPGRAY_DEFAULT_SCENES_DIR}/cornell_box.obj
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/default-scenes.sh ${FPGRAY_DEFAULT_SCENES_DIR}
  DEPENDS ${PROJECT_SOURCE_DIR}/scripts/default-scenes.sh
          ${PROJECT_SOURCE_DIR}/scripts/cornell-box.sh
  COMMENT "Default scenes in ${FPGRAY_DEFAULT_SCENES_DIR}")
add_custom_target(default_scenes ALL DEPENDS ${FPGRAY_DEFAULT_SCENES_DIR}/cornell_box.obj)

if(FPGRAY_BUILD_TESTS AND EXISTS "${PROJECT_SOURCE_DIR}/../shared/scenes/cornell_box.obj")
  # the written box has the triangles of the box Embree ships, in its order
  add_test(NAME default_scene_box_is_cornells
    COMMAND sh -c "awk -f \"$0/scripts/obj-triangles.awk\" \"$1/cornell_box.obj\" > box.tri && awk -f \"$0/scripts/obj-triangles.awk\" \"$0/../shared/scenes/cornell_box.obj\" > ref.tri && test -s ref.tri && diff box.tri ref.tri"
            ${PROJECT_SOURCE_DIR} ${FPGRAY_DEFAULT_SCENES_DIR})
  set_tests_properties(default_scene_box_is_cornells PROPERTIES LABELS examples)
endif()
