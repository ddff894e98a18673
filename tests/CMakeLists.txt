# One GoogleTest executable per area (tests/<area>/*.cpp), each test registered with ctest.
include(GoogleTest)

# The deployable follower: lfsim::control and lfsim::vision, and nothing else. It fails to
# build or link as soon as either needs the simulator.
add_executable(lfsim_deploy_tests ${CMAKE_CURRENT_SOURCE_DIR}/deploy/follower_without_sim_test.cpp)
# lfsim_test_support is checked at configure time to bring no simulator with it.
target_link_libraries(lfsim_deploy_tests PRIVATE lfsim::control lfsim::vision lfsim::test_support
                      lfsim_options GTest::gtest GTest::gtest_main)
gtest_discover_tests(lfsim_deploy_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS deploy)

foreach(area vision sim render camera control loop)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(NOT sources)
    continue()
  endif()
  add_executable(lfsim_${area}_tests ${sources})
  target_link_libraries(lfsim_${area}_tests PRIVATE lfsim::harness lfsim::dataset lfsim::test_support
                        lfsim_options GTest::gtest GTest::gtest_main GTest::gmock)
  target_include_directories(lfsim_${area}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(lfsim_${area}_tests PRIVATE
    LFSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LFSIM_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
    LFSIM_CLI="$<TARGET_FILE:lfsim>" LFSIM_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
  add_dependencies(lfsim_${area}_tests lfsim)
  gtest_discover_tests(lfsim_${area}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${area})
endforeach()

# White-box tests, through the internals targets (never by relative paths): the scene
# reader's pieces (sim), single camera stages and the `cmos:` section parser (camera), the
# DEFLATE Huffman coder (sim, dataset encoders).
target_link_libraries(lfsim_sim_tests PRIVATE lfsim_sim_internals lfsim_dataset_internals)
target_link_libraries(lfsim_camera_tests PRIVATE lfsim_sim_internals)
# The output layer (atomic files, the temporaries a signal deletes), tested directly.
target_link_libraries(lfsim_control_tests PRIVATE lfsim::io)

# The CI campaign (scenes/campaigns/ci.yaml, docs/campaigns.md): every shipped following
# scene x every camera preset x 3 seeds at 320x240, from an empty folder (a folder left
# from an earlier run would only be merged). Minutes rather than seconds: label
# `campaign`, so that a run can leave it out (ctest -LE campaign).
add_test(NAME campaign_ci
         COMMAND sh -c "rm -rf \"$1\" && exec \"$2\" campaign \"$3\" --jobs 2 --quiet --out \"$1\"" campaign_ci
                 ${CMAKE_CURRENT_BINARY_DIR}/campaign-ci $<TARGET_FILE:lfsim> ${PROJECT_SOURCE_DIR}/scenes/campaigns/ci.yaml)
set_tests_properties(campaign_ci PROPERTIES LABELS campaign TIMEOUT 900)

# Slurm job arrays on a real single-node cluster (label slurm, docs/scaling.md): the
# fixture's setup test starts the cluster under the build tree, its cleanup test stops it;
# where Slurm cannot run (not root, slurm-wlm or munge missing) every case is skipped,
# saying why.
set(LFSIM_SLURM_CLUSTER ${CMAKE_BINARY_DIR}/slurm-cluster)
add_test(NAME slurm.cluster_start COMMAND ${PROJECT_SOURCE_DIR}/tools/slurm/cluster.sh start ${LFSIM_SLURM_CLUSTER})
set_tests_properties(slurm.cluster_start PROPERTIES FIXTURES_SETUP slurm_cluster LABELS slurm SKIP_RETURN_CODE 3
                     RESOURCE_LOCK slurm_cluster)
add_test(NAME slurm.cluster_stop COMMAND ${PROJECT_SOURCE_DIR}/tools/slurm/cluster.sh stop ${LFSIM_SLURM_CLUSTER})
set_tests_properties(slurm.cluster_stop PROPERTIES FIXTURES_CLEANUP slurm_cluster LABELS slurm
                     RESOURCE_LOCK slurm_cluster)
foreach(case dataset stress campaign)
  add_test(NAME slurm.${case} COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_case.sh ${case} $<TARGET_FILE:lfsim>
           ${LFSIM_SLURM_CLUSTER} ${CMAKE_CURRENT_BINARY_DIR}/slurm-work)
  # One case at a time: both fill the one node's two cores.
  set_tests_properties(slurm.${case} PROPERTIES FIXTURES_REQUIRED slurm_cluster LABELS slurm SKIP_RETURN_CODE 77
                       RESOURCE_LOCK slurm_cluster TIMEOUT 240)
endforeach()

# The dataset formats through readers written from their documentation (standard-library
# Python): YOLO pose labels and the COCO fields pycocotools and torchvision read; the
# pycocotools case runs COCOeval itself and is skipped where pycocotools is missing
# (docs/datasets.md, "What the readers need"). Each makes its own small dataset (seconds).
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  set(LFSIM_READER_SCENE ${PROJECT_SOURCE_DIR}/scenes/dataset-randomised.yaml)
  add_test(NAME dataset.yolo_pose_reader
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dataset/yolo_pose_reader.py $<TARGET_FILE:lfsim>
                   ${LFSIM_READER_SCENE} ${CMAKE_CURRENT_BINARY_DIR}/dataset-readers)
  foreach(mode fields pycocotools)
    add_test(NAME dataset.coco_reader_${mode}
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dataset/coco_reader.py ${mode}
                     $<TARGET_FILE:lfsim> ${LFSIM_READER_SCENE} ${CMAKE_CURRENT_BINARY_DIR}/dataset-readers)
  endforeach()
  # PyTorch's default_collate on labels with and without --missing-points zeros; skipped
  # without python3-torch.
  add_test(NAME dataset.collate_torch
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dataset/collate_torch.py $<TARGET_FILE:lfsim>
                   ${LFSIM_READER_SCENE} ${CMAKE_CURRENT_BINARY_DIR}/dataset-readers)
  # Tag datasets through the same readers, and webdataset against coco of the same scene:
  # keypoints equal the labels' tag corners (docs/datasets.md, "Tags").
  set(LFSIM_READER_TESTS dataset.yolo_pose_reader dataset.coco_reader_fields dataset.coco_reader_pycocotools
                         dataset.collate_torch)
  foreach(kind checker apriltag aruco)
    if(NOT kind STREQUAL checker)
      add_test(NAME dataset.yolo_pose_reader_${kind}
               COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dataset/yolo_pose_reader.py
                       $<TARGET_FILE:lfsim> ${LFSIM_READER_SCENE} ${CMAKE_CURRENT_BINARY_DIR}/dataset-readers ${kind})
      add_test(NAME dataset.coco_reader_fields_${kind}
               COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dataset/coco_reader.py fields
                       $<TARGET_FILE:lfsim> ${LFSIM_READER_SCENE} ${CMAKE_CURRENT_BINARY_DIR}/dataset-readers ${kind})
      list(APPEND LFSIM_READER_TESTS dataset.yolo_pose_reader_${kind} dataset.coco_reader_fields_${kind})
    endif()
    add_test(NAME dataset.webdataset_reader_${kind}
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/dataset/webdataset_reader.py
                     $<TARGET_FILE:lfsim> ${LFSIM_READER_SCENE} ${CMAKE_CURRENT_BINARY_DIR}/dataset-readers ${kind})
    list(APPEND LFSIM_READER_TESTS dataset.webdataset_reader_${kind})
  endforeach()
  set_tests_properties(${LFSIM_READER_TESTS} PROPERTIES LABELS dataset SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()

# The photo eval without photographs: --photos folders without any exit 2, none installed
# exits 1 (docs/errors.md). Seconds; the second half needs root (a private mount namespace
# hides the installed photographs) and is skipped without it.
if(TARGET lfsim_eval_detect_photos)
  add_test(NAME eval_detect_photos.missing_photos
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vision/eval_photos_missing.sh $<TARGET_FILE:lfsim_eval_detect_photos>
                   ${CMAKE_CURRENT_BINARY_DIR}/eval-photos-missing)
  set_tests_properties(eval_detect_photos.missing_photos PROPERTIES LABELS vision SKIP_RETURN_CODE 77 TIMEOUT 60)
endif()

# The answer hash of exact speed-ups: stable on the committed photo-corpus subset, sensitive
# to the images, bad input exit 2 (docs/errors.md). About a second.
if(TARGET lfsim_eval_detect_hash)
  add_test(NAME eval_detect_hash.stable_and_bad_input
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/vision/eval_detect_hash.sh $<TARGET_FILE:lfsim_eval_detect_hash>
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/photo-corpus ${CMAKE_CURRENT_BINARY_DIR}/eval-detect-hash)
  set_tests_properties(eval_detect_hash.stable_and_bad_input PROPERTIES LABELS vision TIMEOUT 60)
endif()

# The render cost tool: one frame each with the pattern filter on and off, bad input exit 2
# (docs/performance.md, "The pattern filter"). Seconds.
if(TARGET lfsim_eval_render_cost)
  add_test(NAME eval_render_cost.runs_and_bad_input
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/render/eval_render_cost.sh $<TARGET_FILE:lfsim_eval_render_cost>
                   ${CMAKE_CURRENT_BINARY_DIR}/eval-render-cost)
  set_tests_properties(eval_render_cost.runs_and_bad_input PROPERTIES LABELS render TIMEOUT 120
                       ENVIRONMENT LP_NUM_THREADS=0)
endif()
