# pbrt-v3 on the card (docs/pbrt.md). pbrt itself is built by build.sh
# (make pbrt), not here; this is the dump checker the pbrt tests use.
add_executable(pbrt-dump-check dump-check/pbrt_dump_check.cpp)
target_link_libraries(pbrt-dump-check PRIVATE fpgray_examples_common)
set_target_properties(pbrt-dump-check PROPERTIES
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})

if(FPGRAY_BUILD_TESTS)
  # a missing dump is a one-line error with exit status 2, and so is a
  # missing option or a --batch that is not a count; nothing is half-checked
  add_test(NAME pbrt_dump_check_rejects_bad_input
    COMMAND ${CMAKE_COMMAND} -E env sh -c
      "$<TARGET_FILE:pbrt-dump-check> --dump /nonexistent 2> err.txt; test $? = 2 && grep -q 'cannot open' err.txt && ! $<TARGET_FILE:pbrt-dump-check> 2>/dev/null && ! $<TARGET_FILE:pbrt-dump-check> --bogus 2>/dev/null && for b in 0 x 4k; do $<TARGET_FILE:pbrt-dump-check> --dump /nonexistent --batch $b 2> err.txt; test $? = 2 && grep -q 'batch needs a number of rays' err.txt || exit 1; done")
  # the scene variants: settings and accelerator set, the missing files of
  # shared/scenes/pbrt-v3 swapped (and said), the originals untouched
  set(variant ${CMAKE_CURRENT_BINARY_DIR}/test-variant)
  add_test(NAME pbrt_scene_variant_generator
    COMMAND sh -c "rm -rf ${variant} && python3 ${CMAKE_CURRENT_SOURCE_DIR}/make-scene-variant.py --scene ${FPGRAY_SCENES_DIR}/pbrt-v3/bathroom/bathroom.pbrt --out ${variant} --name v --size 12x7 --spp 3 --image x.pfm --accel fpgray --accel-param '\"string device\" \"emu\"' 2> ${variant}.log && grep -q 'ceramic.bsdf. missing -> plastic' ${variant}.log && grep -q 'WoodFine0016_L.png. missing -> constant' ${variant}.log && grep -q '^Accelerator \"fpgray\" \"string device\" \"emu\"' ${variant}/v.pbrt && grep -q 'xresolution. \\[ 12 \\]' ${variant}/v.pbrt && grep -q 'pixelsamples. \\[ 3 \\]' ${variant}/v.pbrt && ! grep -v '#' ${variant}/v.pbrt | grep -q ceramic && test -d ${variant}/geometry && ! python3 ${CMAKE_CURRENT_SOURCE_DIR}/make-scene-variant.py --scene /nonexistent.pbrt --out ${variant} --name v --size 1x1 --spp 1 --image x.pfm 2>/dev/null")
  # the guest render's scene: every face of the OBJ (all triangles in the
  # teapot) becomes one triangle; a face naming a vertex that is not there
  # is refused with its line number
  set(objscene ${CMAKE_CURRENT_BINARY_DIR}/test-objscene)
  add_test(NAME pbrt_obj_scene_generator
    COMMAND sh -c "mkdir -p ${objscene} && cd ${objscene} && python3 ${CMAKE_CURRENT_SOURCE_DIR}/make-obj-scene.py --obj ${FPGRAY_SCENES_DIR}/teapot.obj --out t.pbrt --image t.pfm --accel fpgray 2> t.log && grep -q \": $(grep -c '^f ' ${FPGRAY_SCENES_DIR}/teapot.obj) triangles of\" t.log && grep -q '^Accelerator \"fpgray\"' t.pbrt && printf 'v 0 0 0\\nv 1 0 0\\nf 1 2 3\\n' > bad.obj && ! python3 ${CMAKE_CURRENT_SOURCE_DIR}/make-obj-scene.py --obj bad.obj --out b.pbrt --image b.pfm 2> bad.log && grep -q 'bad.obj:3: a face needs 3 or more existing vertices' bad.log")
  set_tests_properties(pbrt_dump_check_rejects_bad_input pbrt_scene_variant_generator
    pbrt_obj_scene_generator PROPERTIES LABELS examples)
endif()
# its restatement of pbrt's triangle test must round as pbrt does
target_compile_options(pbrt-dump-check PRIVATE -ffp-contract=off -fno-fast-math)
