# libFuzzer targets, one per input the CLI reads (docs/fuzzing.md). Configured only with
# LFSIM_FUZZ=ON (clang): the libraries then carry -fsanitize=fuzzer-no-link,address,undefined
# through lfsim_options, and each target here links the fuzzer's main().
set(LFSIM_FUZZERS scene calibration_csv calibration_json image dataset_check operator_csv stress_grid)

add_custom_target(lfsim_fuzz_all)
foreach(name ${LFSIM_FUZZERS})
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE lfsim::harness lfsim::dataset lfsim_options)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE LFSIM_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
                             LFSIM_FUZZ_DATASETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/dataset")
  add_dependencies(lfsim_fuzz_all fuzz_${name})
endforeach()
