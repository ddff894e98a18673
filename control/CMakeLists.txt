# lfsim::control: measurement filtering, the follower controller and the closed loop.
file(GLOB_RECURSE LFSIM_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(lfsim_control ${LFSIM_CONTROL_SOURCES})
add_library(lfsim::control ALIAS lfsim_control)
target_include_directories(lfsim_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lfsim_control
  PUBLIC lfsim::vision lfsim::sim Eigen3::Eigen
  PRIVATE lfsim_options)
target_compile_definitions(lfsim_control PRIVATE LFSIM_VERSION="${PROJECT_VERSION}")
