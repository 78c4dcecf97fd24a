find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per folder of tests/ that holds *_test.cpp files, so a new test file
# needs no edit here. Each folder links the narrowest library it tests, which keeps the layers
# honest (signal, data and modal tests cannot reach models). Tests find the project (and its
# reference results in tests/reference/) and the ttfit binary through compile definitions.
set(TTFIT_TEST_TIMEOUT_S 900)
set(TTFIT_SLOW_TEST_DIRS "^(estimation/calibration|scenarios/diagnosis|scenarios/tritone|scenarios/batch|scenarios/tune|report/shipped)$")
file(GLOB_RECURSE TTFIT_TEST_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
set(TTFIT_TEST_DIRS "")
foreach(f ${TTFIT_TEST_FILES})
  get_filename_component(d ${f} DIRECTORY)
  list(APPEND TTFIT_TEST_DIRS ${d})
endforeach()
list(REMOVE_DUPLICATES TTFIT_TEST_DIRS)
foreach(d ${TTFIT_TEST_DIRS})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${d})
  # The sanitized build runs only the suites not labelled `slow` (scripts/check): the slow ones
  # are not compiled there at all, which saves their sanitized build time.
  if(TTFIT_SANITIZE AND rel MATCHES "${TTFIT_SLOW_TEST_DIRS}")
    continue()
  endif()
  string(REPLACE "/" "_" name "${rel}")
  file(GLOB srcs CONFIGURE_DEPENDS ${d}/*_test.cpp ${d}/*_helpers.cpp)
  if(rel MATCHES "^(scenarios/diagnosis|estimation/diagnosis)$")  # measurements made from models
    list(APPEND srcs ${CMAKE_CURRENT_SOURCE_DIR}/estimation/calibration/synthetic_helpers.cpp)
  endif()
  add_executable(test_${name} ${srcs})
  if(rel MATCHES "^estimation/signal")
    set(lib ttfit_signal)
  elseif(rel MATCHES "^(estimation/data|bad_inputs)")
    set(lib ttfit_data)
  elseif(rel MATCHES "^estimation/modal")
    set(lib ttfit_modal)
  elseif(rel MATCHES "^models")
    set(lib ttfit_models)
  elseif(rel MATCHES "^report")
    set(lib ttfit_report)
  else()
    set(lib ttfit_estimation)
  endif()
  target_link_libraries(test_${name} PRIVATE ${lib} GTest::gtest GTest::gtest_main)
  # precompiled headers (TTFIT_PCH, ../CMakeLists.txt): the first test executable's, with
  # GoogleTest's, reused by the others
  if(NOT TTFIT_TEST_PCH_TARGET)
    set(TTFIT_TEST_PCH_TARGET test_${name})
    ttfit_pch(test_${name} HEADERS <gtest/gtest.h>)
  else()
    ttfit_pch(test_${name} REUSE_FROM ${TTFIT_TEST_PCH_TARGET})
  endif()
  if(rel MATCHES "^(scenarios/diagnosis|report/shipped|cli)$")  # reports of folders these tests make
    target_link_libraries(test_${name} PRIVATE ttfit_report ttfit_estimation)
  endif()
  target_compile_definitions(test_${name} PRIVATE
    TTFIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    TTFIT_BINARY="${CMAKE_BINARY_DIR}/ttfit"
    TTFIT_TEST_OUTPUT_DIR="${CMAKE_BINARY_DIR}/test_output")  # screenshots and files to look at
  if(rel MATCHES "^(cli|scenarios|robustness|bad_inputs|report)")
    add_dependencies(test_${name} ttfit)
  endif()
  # Suites that take minutes under the sanitizers are labelled `slow`: scripts/check runs them in
  # the Release build only (ctest -LE slow in build-asan/).
  set(labels fast)
  if(rel MATCHES "${TTFIT_SLOW_TEST_DIRS}")
    set(labels slow)
  endif()
  # Every test ends within TTFIT_TEST_TIMEOUT_S: a test that hangs fails by its name and the run
  # goes on (the longest take about 3 minutes, under the sanitizers).
  gtest_discover_tests(test_${name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR} DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS ${labels} TIMEOUT ${TTFIT_TEST_TIMEOUT_S})
endforeach()

# The Python module's tests (tests/python, pytest from Debian's python3-pytest), against the CLI.
if(TTFIT_PYTHON)
  add_test(NAME python_module COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_module PROPERTIES LABELS fast TIMEOUT ${TTFIT_TEST_TIMEOUT_S} WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;TTFIT_SOURCE_DIR=${CMAKE_SOURCE_DIR};TTFIT_BINARY=${CMAKE_BINARY_DIR}/ttfit")
  # The virtual test against an independent numpy/scipy (LSODA) simulation of the same rig
  # records (benchmarks/scipy_rig.py, Debian's python3-scipy and python3-yaml): both at rtol
  # 1e-10, every tone's TTFRF within 1e-6 (measured: <= 2.8e-7; a weak tone at 1/30 of the
  # input amplifies the integrators' absolute error). About 35 s.
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import scipy, yaml" RESULT_VARIABLE ttfit_no_scipy OUTPUT_QUIET ERROR_QUIET)
  if(ttfit_no_scipy)
    message(WARNING "python3-scipy or python3-yaml missing (scripts/setup installs them): test scipy_cross_check left out")
  else()
    add_test(NAME scipy_cross_check COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/benchmarks/scipy_rig.py --quick
      --ttfit ${CMAKE_BINARY_DIR}/ttfit --rtol 1e-10 --ttfit-args "--integrator bdf --rtol 1e-10" --max-error 1e-6)
    set_tests_properties(scipy_cross_check PROPERTIES LABELS slow TIMEOUT ${TTFIT_TEST_TIMEOUT_S}
      ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1")
  endif()
endif()
