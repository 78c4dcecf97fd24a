cmake_minimum_required(VERSION 3.20)
project(ttfit VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TTFIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TTFIT_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(TTFIT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TTFIT_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; implies the sanitizers)" OFF)
# The Python module `ttfit` (python/, docs/python.md), built against Debian's python3 and
# pybind11 (scripts/setup installs them). Off in the sanitizer builds: an instrumented extension
# module needs the sanitizer runtime preloaded into the interpreter.
option(TTFIT_PYTHON "Build the Python module (pybind11)" ON)
if(TTFIT_SANITIZE OR TTFIT_FUZZ)
  set(TTFIT_PYTHON OFF)
endif()

if(TTFIT_SANITIZE OR TTFIT_FUZZ)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TTFIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TTFIT_FUZZ needs clang (scripts/fuzz configures it)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(SUNDIALS REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(Ceres REQUIRED)
find_package(NLopt REQUIRED)
find_package(Threads REQUIRED)
if(TTFIT_PYTHON)
  # Debian's interpreter, where python3-numpy and python3-pytest install (not one on PATH first)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG)
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(FATAL_ERROR "TTFIT_PYTHON: needs python3-dev and pybind11-dev (scripts/setup installs them), or "
                        "-DTTFIT_PYTHON=OFF")
  endif()
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)  # the libraries are linked into the extension module
endif()


# Precompiled headers (TTFIT_PCH): the standard and third-party headers nearly every source
# includes are parsed once per kind of target instead of once per source. The libraries share
# ttfit_common's (compiled alike: -fPIC where the Python module is built), the ttfit executable and
# the benchmarks one (-fPIE), the test executables one with GoogleTest (tests/CMakeLists.txt).
# Measured on 2 cores: about 10 % less compiler CPU time; the build is bound by template
# instantiation and optimisation, not by parsing (a source compiles 0.7-1.6 s faster). Third-party
# headers only: every source still includes what it uses, from the project and from those
# libraries. A target that reuses a PCH links Eigen for its include path, so that a compiler which
# rejects the PCH parses the headers instead (the others are in /usr/include). Reusing a PCH makes
# the target wait for the one that makes it (each test executable for the first).
option(TTFIT_PCH "Precompiled headers for the standard and third-party headers" ON)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "GNU" OR TTFIT_FUZZ)
  set(TTFIT_PCH OFF)  # GCC skips a PCH made with other macros; clang refuses the compile instead
elseif(CMAKE_CXX_COMPILER_LAUNCHER MATCHES "ccache")
  set(TTFIT_PCH OFF)  # ccache does not cache a compile that uses a PCH (without sloppiness settings)
endif()
message(STATUS "ttfit: precompiled headers ${TTFIT_PCH}")
set(TTFIT_PCH_HEADERS <algorithm> <array> <chrono> <cmath> <complex> <cstdio> <filesystem> <fstream> <functional>
    <map> <memory> <optional> <set> <sstream> <stdexcept> <string> <utility> <vector>
    <Eigen/Dense> <fmt/format.h> <yaml-cpp/yaml.h> <nlohmann/json.hpp>)
# ttfit_pch(TARGET [REUSE_FROM OTHER] [HEADERS...]): TARGET's own PCH of TTFIT_PCH_HEADERS (and
# HEADERS), or OTHER's.
function(ttfit_pch target)
  if(NOT TTFIT_PCH)
    return()
  endif()
  cmake_parse_arguments(PCH "" "REUSE_FROM" "HEADERS" ${ARGN})
  target_link_libraries(${target} PRIVATE Eigen3::Eigen)
  if(PCH_REUSE_FROM)
    target_precompile_headers(${target} REUSE_FROM ${PCH_REUSE_FROM})
  else()
    target_precompile_headers(${target} PRIVATE ${TTFIT_PCH_HEADERS} ${PCH_HEADERS})
  endif()
endfunction()

# common: layer-neutral utilities (atomic file output, output folders, ParallelFor)
file(GLOB TTFIT_COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/common/*.cpp)
# the git commit of the source tree, for provenance (common/provenance.hpp), refreshed every build
set(TTFIT_GIT_COMMIT_CPP ${CMAKE_BINARY_DIR}/generated/git_commit.cpp)
add_custom_target(ttfit_git_commit
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${TTFIT_GIT_COMMIT_CPP} -P ${CMAKE_SOURCE_DIR}/cmake/git_commit.cmake
  BYPRODUCTS ${TTFIT_GIT_COMMIT_CPP}
  COMMENT "git commit for provenance" VERBATIM)
add_library(ttfit_common ${TTFIT_COMMON_SOURCES} ${TTFIT_GIT_COMMIT_CPP})
add_dependencies(ttfit_common ttfit_git_commit)
# on its one source, not the target: GCC uses a precompiled header only where every -D macro it
# was made with is defined (the libraries reuse ttfit_common's)
set_source_files_properties(${CMAKE_SOURCE_DIR}/common/provenance.cpp PROPERTIES COMPILE_DEFINITIONS TTFIT_VERSION="${PROJECT_VERSION}")
target_include_directories(ttfit_common PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ttfit_common PUBLIC Threads::Threads yaml-cpp fmt::fmt)  # parallel_for; yaml_patch
target_link_libraries(ttfit_common PRIVATE nlohmann_json::nlohmann_json)  # output_folder reads a manifest
ttfit_pch(ttfit_common)

# models: physics only (network, elements, linearisation, time integration)
file(GLOB_RECURSE TTFIT_MODELS_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/models/*.cpp)
add_library(ttfit_models ${TTFIT_MODELS_SOURCES})
ttfit_pch(ttfit_models REUSE_FROM ttfit_common)
add_library(ttfit::models ALIAS ttfit_models)
target_include_directories(ttfit_models PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ttfit_models PUBLIC ttfit_common Eigen3::Eigen yaml-cpp fmt::fmt
  PRIVATE SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunlinsoldense_shared
          SUNDIALS::sunlinsolband_shared SUNDIALS::sunmatrixdense_shared SUNDIALS::sunmatrixband_shared)

# estimation/signal: pure signal processing, depends on nothing in models
file(GLOB_RECURSE TTFIT_SIGNAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/estimation/signal/*.cpp)
add_library(ttfit_signal ${TTFIT_SIGNAL_SOURCES})
ttfit_pch(ttfit_signal REUSE_FROM ttfit_common)
add_library(ttfit::signal ALIAS ttfit_signal)
target_include_directories(ttfit_signal PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ttfit_signal PUBLIC ttfit_common Eigen3::Eigen yaml-cpp fmt::fmt)

# estimation/data: the ttfit-dataset format (HDF5, CSV, MAT import), validation; uses signal
file(GLOB_RECURSE TTFIT_DATA_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/estimation/data/*.cpp)
add_library(ttfit_data ${TTFIT_DATA_SOURCES})
ttfit_pch(ttfit_data REUSE_FROM ttfit_common)
add_library(ttfit::data ALIAS ttfit_data)
target_include_directories(ttfit_data PUBLIC ${CMAKE_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(ttfit_data PUBLIC ttfit_signal ${HDF5_C_LIBRARIES})

# estimation/modal: fn, zeta, anti-resonance and cut-off metrics of FRFs; knows no models
file(GLOB_RECURSE TTFIT_MODAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/estimation/modal/*.cpp)
add_library(ttfit_modal ${TTFIT_MODAL_SOURCES})
ttfit_pch(ttfit_modal REUSE_FROM ttfit_common)
add_library(ttfit::modal ALIAS ttfit_modal)
target_include_directories(ttfit_modal PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ttfit_modal PUBLIC Eigen3::Eigen fmt::fmt)

# estimation: everything that compares models with measurements (virtual test, calibration,
# diagnosis, report) on top of the pieces above
file(GLOB_RECURSE TTFIT_ESTIMATION_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/estimation/*.cpp)
list(FILTER TTFIT_ESTIMATION_SOURCES EXCLUDE REGEX "/estimation/(signal|data|modal)/")
add_library(ttfit_estimation ${TTFIT_ESTIMATION_SOURCES})
ttfit_pch(ttfit_estimation REUSE_FROM ttfit_common)
add_library(ttfit::estimation ALIAS ttfit_estimation)
target_include_directories(ttfit_estimation PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ttfit_estimation PUBLIC ttfit_models ttfit_signal ttfit_data ttfit_modal
  nlohmann_json::nlohmann_json Ceres::ceres NLopt::nlopt Threads::Threads)
# the MPI form of ttfit batch (mpirun -n K ttfit batch ... --mpi: Debian's Open MPI)
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  set_source_files_properties(${CMAKE_SOURCE_DIR}/estimation/batch/batch_mpi.cpp PROPERTIES COMPILE_DEFINITIONS TTFIT_HAVE_MPI)
  target_link_libraries(ttfit_estimation PUBLIC MPI::MPI_C)
else()
  message(WARNING "no MPI (libopenmpi-dev): ttfit batch --mpi will refuse to run")
endif()

# report: the HTML report of an output folder (reads result files only: no models, no physics).
# Its script and style sheet and the charting library (Plotly, installed by scripts/setup with
# `npm ci` from third_party/plotly/package-lock.json) are embedded into the binary, so a report
# is made and opened without any network or installed file.
set(TTFIT_CHART_DIR ${CMAKE_SOURCE_DIR}/third_party/plotly/node_modules/plotly.js-cartesian-dist-min)
set(TTFIT_REPORT_ASSETS ${CMAKE_SOURCE_DIR}/report/assets/report.js ${CMAKE_SOURCE_DIR}/report/assets/report.css)
add_library(ttfit_report ${CMAKE_SOURCE_DIR}/report/report.cpp ${CMAKE_SOURCE_DIR}/report/assets.cpp
  ${CMAKE_SOURCE_DIR}/report/browser.cpp)
target_include_directories(ttfit_report PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(ttfit_report PUBLIC ttfit_common nlohmann_json::nlohmann_json fmt::fmt)
ttfit_pch(ttfit_report REUSE_FROM ttfit_common)
file(SHA256 ${CMAKE_SOURCE_DIR}/report/assets/report.js TTFIT_REPORT_JS_SHA)
file(SHA256 ${CMAKE_SOURCE_DIR}/report/assets/report.css TTFIT_REPORT_CSS_SHA)
set(TTFIT_REPORT_DEFS TTFIT_REPORT_JS="${CMAKE_SOURCE_DIR}/report/assets/report.js"
    TTFIT_REPORT_CSS="${CMAKE_SOURCE_DIR}/report/assets/report.css"
    TTFIT_ASSET_SHA="${TTFIT_REPORT_JS_SHA}${TTFIT_REPORT_CSS_SHA}")
set(TTFIT_ASSET_FILES ${TTFIT_REPORT_ASSETS})
if(EXISTS ${TTFIT_CHART_DIR}/plotly-cartesian.min.js AND EXISTS ${TTFIT_CHART_DIR}/package.json)
  file(READ ${TTFIT_CHART_DIR}/package.json TTFIT_CHART_PACKAGE)
  string(JSON TTFIT_CHART_VERSION GET "${TTFIT_CHART_PACKAGE}" version)
  file(SHA256 ${TTFIT_CHART_DIR}/plotly-cartesian.min.js TTFIT_CHART_SHA)
  list(APPEND TTFIT_REPORT_DEFS TTFIT_CHART_JS="${TTFIT_CHART_DIR}/plotly-cartesian.min.js"
       TTFIT_CHART_VERSION="${TTFIT_CHART_VERSION}" TTFIT_CHART_SHA="${TTFIT_CHART_SHA}")
  list(APPEND TTFIT_ASSET_FILES ${TTFIT_CHART_DIR}/plotly-cartesian.min.js ${TTFIT_CHART_DIR}/package.json)
  message(STATUS "ttfit report: charting library Plotly.js ${TTFIT_CHART_VERSION}")
else()
  message(WARNING "ttfit report: no charting library in ${TTFIT_CHART_DIR} (scripts/setup installs it with npm ci); "
                  "ttfit report will refuse to run")
endif()
set_source_files_properties(${CMAKE_SOURCE_DIR}/report/assets.cpp PROPERTIES COMPILE_DEFINITIONS "${TTFIT_REPORT_DEFS}"
                            OBJECT_DEPENDS "${TTFIT_ASSET_FILES}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${TTFIT_ASSET_FILES})

# the ttfit executable: argument parsing and printing only
file(GLOB TTFIT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/cli/*.cpp)
add_executable(ttfit ${TTFIT_CLI_SOURCES})
target_link_libraries(ttfit PRIVATE ttfit_estimation ttfit_report CLI11::CLI11)
ttfit_pch(ttfit)

if(TTFIT_PYTHON)
  pybind11_add_module(ttfit_python ${CMAKE_SOURCE_DIR}/python/ttfit_python.cpp)
  set_target_properties(ttfit_python PROPERTIES OUTPUT_NAME ttfit LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
  target_link_libraries(ttfit_python PRIVATE ttfit_estimation)
endif()

if(TTFIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TTFIT_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(TTFIT_FUZZ)
  add_subdirectory(fuzz)
endif()
