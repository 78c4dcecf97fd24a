# libFuzzer targets (scripts/fuzz builds and runs them): each fuzz/fuzz_*.cpp is one program
# fuzz_<name>, linked against the library it exercises, with its seed corpus in
# fuzz/corpus/<name>/.
file(GLOB TTFIT_FUZZ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(src ${TTFIT_FUZZ_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ttfit_estimation)
  target_compile_definitions(${name} PRIVATE TTFIT_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
