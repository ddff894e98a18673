# lfsim::core: the types every other target shares (planar poses and twists, the frame
# conventions, angle units, the ground truth of an instant). Header-only, Eigen alone:
# the deployable follower (lfsim::control) and the simulator (lfsim::sim) both build on it.
add_library(lfsim_core INTERFACE)
add_library(lfsim::core ALIAS lfsim_core)
target_include_directories(lfsim_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lfsim_core INTERFACE Eigen3::Eigen)
