# The lfsim CLI: one executable, one file per subcommand group (cmd_*.cpp), each
# registering itself through tools/lfsim/command.hpp.
file(GLOB LFSIM_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lfsim/*.cpp)
add_executable(lfsim ${LFSIM_CLI_SOURCES})
target_link_libraries(lfsim PRIVATE lfsim::harness lfsim::dataset lfsim::io lfsim_options
                      CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_definitions(lfsim PRIVATE LFSIM_VERSION="${PROJECT_VERSION}")

if(LFSIM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  file(GLOB LFSIM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp
       ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.hpp)
  add_executable(lfsim_bench ${LFSIM_BENCH_SOURCES})
  # spng, zlib and libdeflate: the PNG encoders the dataset's own writer is compared with.
  target_link_libraries(lfsim_bench PRIVATE lfsim::harness lfsim::dataset lfsim_dataset_internals
                        lfsim::test_support lfsim_options benchmark::benchmark_main
                        PkgConfig::SPNG PkgConfig::LIBDEFLATE ZLIB::ZLIB)
  target_compile_definitions(lfsim_bench PRIVATE LFSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Regenerates the golden detection case in tests/data (see the file's header).
if(TARGET lfsim_test_support)
  add_executable(lfsim_make_sample_frame ${CMAKE_CURRENT_SOURCE_DIR}/testdata/make_sample_frame.cpp)
  target_link_libraries(lfsim_make_sample_frame PRIVATE lfsim::test_support lfsim_options)
endif()

# Evaluation tools: print the numbers the docs quote. Calibration objectives on held-out
# points (docs/vision-calibration.md).
add_executable(lfsim_eval_calibration ${CMAKE_CURRENT_SOURCE_DIR}/eval/eval_calibration.cpp)
target_link_libraries(lfsim_eval_calibration PRIVATE lfsim::vision lfsim::core lfsim_options CLI11::CLI11)

# Detector accuracy on photo composites (docs/vision-detection.md): vision and the photo
# corpus generator of lfsim_test_support only, no simulator.
if(TARGET lfsim_test_support)
  add_executable(lfsim_eval_detect_photos ${CMAKE_CURRENT_SOURCE_DIR}/eval/eval_detect_photos.cpp)
  target_link_libraries(lfsim_eval_detect_photos PRIVATE lfsim::vision lfsim::dataset lfsim::test_support lfsim_options)
  # A hash of every answer on photo composites and image files, before and after a change
  # meant to be exact (docs/vision-detection.md, "Speed").
  add_executable(lfsim_eval_detect_hash ${CMAKE_CURRENT_SOURCE_DIR}/eval/eval_detect_hash.cpp)
  target_link_libraries(lfsim_eval_detect_hash PRIVATE lfsim::vision lfsim::dataset lfsim_options)
endif()

# The identifier's saddle point in rendered frames against its label, with the pattern
# filter on and off (docs/rendering.md, "Pattern filter").
add_executable(lfsim_eval_render_edges ${CMAKE_CURRENT_SOURCE_DIR}/eval/eval_render_edges.cpp)
target_link_libraries(lfsim_eval_render_edges PRIVATE lfsim::harness lfsim_options)

# What a frame of the renderer costs, pattern filter on or off; its render_frames function
# is the callgrind toggle for an instruction count (docs/performance.md, "The pattern filter").
add_executable(lfsim_eval_render_cost ${CMAKE_CURRENT_SOURCE_DIR}/eval/eval_render_cost.cpp)
target_link_libraries(lfsim_eval_render_cost PRIVATE lfsim::harness lfsim_options)

# Recommended OKS sigmas of the COCO keypoints: cornerSubPix's offset from each label on
# a COCO dataset (docs/datasets.md, "OKS sigmas").
add_executable(lfsim_eval_keypoint_sigmas ${CMAKE_CURRENT_SOURCE_DIR}/eval/eval_keypoint_sigmas.cpp)
target_link_libraries(lfsim_eval_keypoint_sigmas PRIVATE lfsim::dataset lfsim_options)

# How far each identifier (checker, AprilTag, ArUco) is found straight ahead
# (docs/fiducials.md, "Range").
add_executable(lfsim_eval_tag_range ${CMAKE_CURRENT_SOURCE_DIR}/eval/eval_tag_range.cpp)
target_link_libraries(lfsim_eval_tag_range PRIVATE lfsim::harness lfsim_options)
target_compile_definitions(lfsim_eval_tag_range PRIVATE LFSIM_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")

# A tag's two measurement sources, the plane homography and the pose by PnP, in the closed
# loop and by distance (docs/fiducials.md, "The tag's pose by PnP").
add_executable(lfsim_eval_tag_pnp ${CMAKE_CURRENT_SOURCE_DIR}/eval/eval_tag_pnp.cpp)
target_link_libraries(lfsim_eval_tag_pnp PRIVATE lfsim::harness lfsim_options)
target_compile_definitions(lfsim_eval_tag_pnp PRIVATE LFSIM_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
