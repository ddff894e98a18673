# libFuzzer targets, one per input the CLI reads (docs/fuzzing.md). Configured only with
# LFSIM_FUZZ=ON (clang): the libraries then carry -fsanitize=fuzzer-no-link,address,undefined
# through lfsim_options, and each target here links the fuzzer's main().
# Each target with the one library it exercises (and what that library brings).
set(LFSIM_FUZZERS scene:sim calibration_csv:vision calibration_json:vision image:vision
    dataset_check:dataset operator_csv:sim stress_grid:harness stress_shard:harness)

add_custom_target(lfsim_fuzz_all)
foreach(entry ${LFSIM_FUZZERS})
  string(REPLACE ":" ";" entry ${entry})
  list(GET entry 0 name)
  list(GET entry 1 library)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE lfsim::${library} lfsim_options)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${name} PRIVATE LFSIM_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
                             LFSIM_FUZZ_DATASETS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/dataset")
  add_dependencies(lfsim_fuzz_all fuzz_${name})
endforeach()
