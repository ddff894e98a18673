# lfsim::dataset: labelled image datasets (lfsim dataset, dataset-check): the sample
# sources that interpret a scene's `dataset:` section, the encoders, the folder, COCO and
# webdataset writers, and the checker.
file(GLOB LFSIM_DATASET_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(lfsim_dataset ${LFSIM_DATASET_SOURCES})
add_library(lfsim::dataset ALIAS lfsim_dataset)
target_include_directories(lfsim_dataset PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(lfsim_dataset
  PUBLIC lfsim::sim Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  PRIVATE lfsim_options lfsim::io PkgConfig::LIBDEFLATE Threads::Threads)
target_compile_definitions(lfsim_dataset PRIVATE LFSIM_VERSION="${PROJECT_VERSION}")

# lfsim_dataset_internals: the private headers of src/ (the encoders' pieces), for
# white-box tests and the PNG encoder benchmark only, as lfsim_sim_internals is for sim/src.
add_library(lfsim_dataset_internals INTERFACE)
target_include_directories(lfsim_dataset_internals INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(lfsim_dataset_internals INTERFACE lfsim::dataset)
