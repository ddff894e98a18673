# lfsim::vision: the code a user also runs on a real robot's images.
# It must never depend on sim/ or control/.
file(GLOB_RECURSE LFSIM_VISION_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(lfsim_vision ${LFSIM_VISION_SOURCES})
add_library(lfsim::vision ALIAS lfsim_vision)
target_include_directories(lfsim_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(lfsim_vision
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS}
  PRIVATE lfsim_options lfsim::io nlohmann_json::nlohmann_json PkgConfig::SPNG JPEG::JPEG
          opencv_aruco opencv_calib3d apriltag::apriltag apriltag::apriltag-utils)
target_compile_definitions(lfsim_vision PRIVATE LFSIM_VERSION="${PROJECT_VERSION}")
