# lfsim::sim: the simulated world (world/, scene/), the renderer (render/) and the
# CMOS camera model (camera/). Box2D and OSMesa stay PRIVATE: no public header shows them.
file(GLOB_RECURSE LFSIM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(lfsim_sim ${LFSIM_SIM_SOURCES})
add_library(lfsim::sim ALIAS lfsim_sim)
target_include_directories(lfsim_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(lfsim_sim
  PUBLIC Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  PRIVATE lfsim_options box2d::box2d yaml-cpp PkgConfig::OSMESA PkgConfig::SPNG PkgConfig::LIBDEFLATE Threads::Threads glm::glm)
target_compile_definitions(lfsim_sim PRIVATE LFSIM_VERSION="${PROJECT_VERSION}"
                           LFSIM_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
