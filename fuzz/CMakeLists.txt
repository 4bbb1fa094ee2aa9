# libFuzzer harnesses, one a reader of outside data (docs/reliability.md). Configured only with
# -DOMNI_FUZZ=ON and clang (`make fuzz` does it in build-fuzz/); never part of the normal build.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "OMNI_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
endif()

# The SIMD kernels select AVX2 with `#pragma GCC target`, which clang does not honour: in this
# build those layers get AVX2 for the whole file (the fuzzing machine must have it).
set(OMNI_FUZZ_AVX2 -mavx2 -mfma -mf16c -mbmi -mbmi2 -mlzcnt)  # x86-64-v3's features
target_compile_options(omni_stereo PRIVATE ${OMNI_FUZZ_AVX2})
target_compile_options(omni_dem PRIVATE ${OMNI_FUZZ_AVX2})

# fuzz_NAME from NAME.cpp, linked with the layers it reads through.
set(OMNI_FUZZ_TARGETS)
function(omni_fuzzer name)
  add_executable(fuzz_${name} ${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${ARGN} omni_flags)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  set(OMNI_FUZZ_TARGETS ${OMNI_FUZZ_TARGETS} fuzz_${name} PARENT_SCOPE)
endfunction()

omni_fuzzer(rig_yaml omni_camera)
omni_fuzzer(kalibr_camchain omni_camera)
omni_fuzzer(corner_file omni_camera)
# The scenario reader alone: the renderer's function multiversioning does not build with clang.
omni_fuzzer(scenario_yaml omni_camera)
target_sources(fuzz_scenario_yaml PRIVATE ${CMAKE_SOURCE_DIR}/src/omni/sim/scenario.cpp)
omni_fuzzer(pipeline_config omni_pipeline)
omni_fuzzer(matcher_config omni_stereo)
omni_fuzzer(frames_csv omni_io)
omni_fuzzer(obstacles_jsonl omni_io)
omni_fuzzer(gt_objects_jsonl omni_io)
omni_fuzzer(dem_grid_json omni_io)
omni_fuzzer(pfm omni_stereo)
omni_fuzzer(sequence_png omni_io)
add_custom_target(omni_fuzz DEPENDS ${OMNI_FUZZ_TARGETS})
