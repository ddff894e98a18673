# lfsim::control: what runs on a robot: the tracker (Kalman filter), the follower
# controller, the measurement sources and their interfaces, the run metrics. It links
# vision and core, nothing of the simulator: tests/deploy proves it by linking nothing else.
add_subdirectory(core)

file(GLOB LFSIM_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(lfsim_control ${LFSIM_CONTROL_SOURCES})
add_library(lfsim::control ALIAS lfsim_control)
target_include_directories(lfsim_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lfsim_control
  PUBLIC lfsim::core lfsim::vision Eigen3::Eigen
  PRIVATE lfsim_options nlohmann_json::nlohmann_json)

# The closed loop and everything else that needs the simulator.
add_subdirectory(harness)
