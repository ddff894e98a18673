# The Python module `lfsim` (docs/python.md): a pybind11 extension `_lfsim` over the C++
# libraries, placed with the package's pure-Python files in ${build}/python/lfsim so that
# PYTHONPATH=build/python imports it straight from the build tree.
pybind11_add_module(lfsim_python MODULE src/module.cpp)
set_target_properties(lfsim_python PROPERTIES OUTPUT_NAME _lfsim
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/lfsim)
target_link_libraries(lfsim_python PRIVATE lfsim::harness lfsim_options nlohmann_json::nlohmann_json)
# The libraries the module links are static: they are compiled as position-independent
# code (-fPIC) so that a shared module can hold them (the toolchain's default -fPIE code
# cannot: its thread_local variables use the local-exec TLS model). The version script
# keeps every symbol but the module's entry point local, so the module's copies of the
# libraries never interpose on (or get interposed by) another extension's.
set_target_properties(lfsim_io lfsim_vision lfsim_control lfsim_sim lfsim_dataset lfsim_harness
                      PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_options(lfsim_python PRIVATE
                    -Wl,--version-script=${CMAKE_CURRENT_SOURCE_DIR}/src/exports.map)
set_property(TARGET lfsim_python APPEND PROPERTY LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/exports.map)

# The package's Python files, copied next to the extension at build time.
file(GLOB LFSIM_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/lfsim/*.py)
foreach(f ${LFSIM_PYTHON_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${PROJECT_BINARY_DIR}/python/lfsim/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${f} ${PROJECT_BINARY_DIR}/python/lfsim/${name}
                     DEPENDS ${f} VERBATIM)
  list(APPEND LFSIM_PYTHON_COPIES ${PROJECT_BINARY_DIR}/python/lfsim/${name})
endforeach()
add_custom_target(lfsim_python_files ALL DEPENDS ${LFSIM_PYTHON_COPIES})
add_dependencies(lfsim_python lfsim_python_files)
target_compile_definitions(lfsim_python PRIVATE LFSIM_VERSION="${PROJECT_VERSION}")

# The pytest suite (python/tests), one ctest case. Exit 77 (skipped) when pytest or numpy
# is missing, saying which.
if(LFSIM_BUILD_TESTS)
  add_test(NAME python_tests
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python
                   LFSIM_CLI=$<TARGET_FILE:lfsim> LFSIM_SCENES_DIR=${PROJECT_SOURCE_DIR}/scenes
                   LFSIM_TEST_DATA_DIR=${PROJECT_SOURCE_DIR}/tests/data
                   ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_pytest.py
                   ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(python_tests PROPERTIES LABELS python SKIP_RETURN_CODE 77)

  # The learned detector's smoke test (tools/learned_detector, docs/learned-detector.md):
  # generates a few hundred small images, trains a tiny model on two threads, about a
  # minute. Exit 77 (skipped) when torch or numpy is missing, saying which.
  add_test(NAME learned_detector_smoke
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python
                   LFSIM_CLI=$<TARGET_FILE:lfsim> LFSIM_SCENES_DIR=${PROJECT_SOURCE_DIR}/scenes
                   ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/learned_detector/smoke_test.py
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(learned_detector_smoke PROPERTIES LABELS python SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
