# lfsim_test_support: what the tests and the benchmarks share (headers lfsim/test/...):
# running the CLI, scratch directories and file helpers, the FNV-1a hash of the golden
# tests, the process CPU timer and the synthetic identifier images. It links lfsim::vision
# and nothing of the simulator, so tests/deploy can use it and still prove that the
# follower builds without the simulator (the configure step checks it).
add_library(lfsim_test_support STATIC src/cli.cpp src/files.cpp)
add_library(lfsim::test_support ALIAS lfsim_test_support)
target_include_directories(lfsim_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lfsim_test_support PUBLIC lfsim::vision PRIVATE lfsim_options)
