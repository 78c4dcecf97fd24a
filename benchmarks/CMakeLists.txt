find_package(benchmark REQUIRED)
# Each benchmarks/*.cpp is one benchmark program.
file(GLOB TTFIT_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${TTFIT_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(bench_${name} ${src})
  target_link_libraries(bench_${name} PRIVATE ttfit_estimation benchmark::benchmark)
  target_compile_definitions(bench_${name} PRIVATE TTFIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  ttfit_pch(bench_${name} REUSE_FROM ttfit)  # compiled as the ttfit executable is (../CMakeLists.txt)
endforeach()
# the regression suite's diagnosis scenarios measure their campaigns as the tests do
target_sources(bench_regression PRIVATE ${CMAKE_SOURCE_DIR}/tests/estimation/calibration/synthetic_helpers.cpp)
