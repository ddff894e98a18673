# The Python module `lfsim` (docs/python.md): a pybind11 extension `_lfsim` over the C++
# libraries, placed with the package's pure-Python files in ${build}/python/lfsim so that
# PYTHONPATH=build/python imports it straight from the build tree.
pybind11_add_module(lfsim_python MODULE src/module.cpp)
set_target_properties(lfsim_python PROPERTIES OUTPUT_NAME _lfsim
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python/lfsim)
target_link_libraries(lfsim_python PRIVATE lfsim::harness lfsim::dataset lfsim_options nlohmann_json::nlohmann_json)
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

# `cmake --install build --component python`: the package into the interpreter's
# dist-packages under the prefix (/usr/local/lib/python3.11/dist-packages by default, on
# Debian's sys.path), or wherever LFSIM_PYTHON_INSTALL_DIR says (relative: to the prefix).
set(LFSIM_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
    CACHE STRING "Where `cmake --install --component python` puts the lfsim package")
install(TARGETS lfsim_python LIBRARY DESTINATION ${LFSIM_PYTHON_INSTALL_DIR}/lfsim COMPONENT python)
install(FILES ${LFSIM_PYTHON_FILES} DESTINATION ${LFSIM_PYTHON_INSTALL_DIR}/lfsim COMPONENT python)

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
  # The install step: the package installed under a scratch prefix imports from there
  # alone (no build tree on the path) and loads the built-in scene.
  add_test(NAME python_install
           COMMAND sh -c "rm -rf \"$1\" && \"$2\" --install \"$3\" --component python --prefix \"$1\" >/dev/null && cd / && PYTHONPATH=\"$1/$4\" \"$5\" -c 'import lfsim, os; assert lfsim.__file__.startswith(os.environ[\"PYTHONPATH\"]), lfsim.__file__; print(lfsim.Scene.default().name)'"
                   python_install ${PROJECT_BINARY_DIR}/python-install ${CMAKE_COMMAND} ${PROJECT_BINARY_DIR}
                   ${LFSIM_PYTHON_INSTALL_DIR} ${Python3_EXECUTABLE})
  set_tests_properties(python_install PROPERTIES LABELS python PASS_REGULAR_EXPRESSION "^default")

  # The learned detector's smoke test (tools/learned_detector, docs/learned-detector.md):
  # generates a few hundred small images, trains a tiny model on one thread, in seconds.
  # Exit 77 (skipped) when torch or numpy is missing, saying which.
  add_test(NAME learned_detector_smoke
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${PROJECT_BINARY_DIR}/python
                   LFSIM_CLI=$<TARGET_FILE:lfsim> LFSIM_SCENES_DIR=${PROJECT_SOURCE_DIR}/scenes
                   ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/learned_detector/smoke_test.py
           WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(learned_detector_smoke PROPERTIES LABELS python SKIP_RETURN_CODE 77 TIMEOUT 300)
endif()
