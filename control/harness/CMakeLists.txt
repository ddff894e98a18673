# lfsim::harness: the closed loop (Simulation), calibration in the sim, the stress sweeps,
# and the GoogleTest helpers of testing.hpp: the follower of lfsim::control run against the
# simulated world of lfsim::sim.
file(GLOB LFSIM_HARNESS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(lfsim_harness ${LFSIM_HARNESS_SOURCES})
add_library(lfsim::harness ALIAS lfsim_harness)
target_include_directories(lfsim_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lfsim_harness
  PUBLIC lfsim::control lfsim::sim lfsim::vision Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  PRIVATE lfsim::dataset lfsim_options lfsim::io yaml-cpp)
