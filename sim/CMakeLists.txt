# lfsim::sim: the simulated world (world/, scene/), the renderer (render/) and the
# CMOS camera model (camera/). Box2D, EGL and OSMesa stay PRIVATE: no public header shows them.
# It builds on lfsim::control only for the controller settings a scene carries.
file(GLOB_RECURSE LFSIM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# One source per render back-end, compiled when it is built (LFSIM_WITH_EGL, LFSIM_WITH_OSMESA).
if(NOT LFSIM_WITH_EGL)
  list(REMOVE_ITEM LFSIM_SIM_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/render/egl_context.cpp)
endif()
if(NOT LFSIM_WITH_OSMESA)
  list(REMOVE_ITEM LFSIM_SIM_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/render/osmesa_context.cpp)
endif()
add_library(lfsim_sim ${LFSIM_SIM_SOURCES})
add_library(lfsim::sim ALIAS lfsim_sim)
target_include_directories(lfsim_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(lfsim_sim
  PUBLIC lfsim::core lfsim::vision lfsim::control Eigen3::Eigen ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  PRIVATE lfsim_options lfsim::io box2d::box2d yaml-cpp Threads::Threads glm::glm)
target_include_directories(lfsim_sim SYSTEM PRIVATE ${LFSIM_GLCOREARB_DIR})
if(LFSIM_WITH_EGL)
  target_link_libraries(lfsim_sim PRIVATE PkgConfig::EGL)
  target_compile_definitions(lfsim_sim PRIVATE LFSIM_HAVE_EGL=1)
endif()
if(LFSIM_WITH_OSMESA)
  target_link_libraries(lfsim_sim PRIVATE PkgConfig::OSMESA)
  target_compile_definitions(lfsim_sim PRIVATE LFSIM_HAVE_OSMESA=1)
endif()
target_compile_definitions(lfsim_sim PRIVATE LFSIM_VERSION="${PROJECT_VERSION}"
                           LFSIM_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")

# The built-in default scene is scenes/default.yaml, compiled in so that the file
# stays the one source of truth; editing it re-runs the configure step.
set(LFSIM_DEFAULT_SCENE_FILE ${PROJECT_SOURCE_DIR}/scenes/default.yaml)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${LFSIM_DEFAULT_SCENE_FILE})
file(READ ${LFSIM_DEFAULT_SCENE_FILE} LFSIM_DEFAULT_SCENE_YAML)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/scene/default_scene.cpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scene.cpp @ONLY)
target_sources(lfsim_sim PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated/default_scene.cpp)

# The CMOS model's per-row loops vectorise only with a sqrt that need not set errno
# (its arguments are never negative) and selects that need not preserve FP traps.
# Neither flag changes a computed value. -ffp-contract=off keeps GCC from fusing a * b + c
# into an FMA in the clones whose target has one (AVX-512): every clone must give the
# same bytes (GCC contracts by default in C++, whatever the -std).
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/src/camera/pipeline.cpp
                            PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-fno-trapping-math;-ffp-contract=off")

# Datasets are a target of their own: sim/dataset/.
add_subdirectory(dataset)

# lfsim_sim_internals: the one way into the private headers of src/ (scene reader pieces,
# single camera stages), for white-box tests only; tests/CMakeLists.txt names the test
# executables that link it. yaml-cpp comes with it because those headers show its types.
add_library(lfsim_sim_internals INTERFACE)
target_include_directories(lfsim_sim_internals INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(lfsim_sim_internals INTERFACE lfsim::sim yaml-cpp)
