# libFuzzer targets: preset fuzz, run by scripts/fuzz.sh. The libraries are built
# with -fsanitize=fuzzer-no-link,address,undefined (the preset's CMAKE_CXX_FLAGS); the fuzz
# executables add -fsanitize=fuzzer, which links libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "ELECTRODEM_BUILD_FUZZ needs clang (libFuzzer): cmake --preset fuzz")
endif()
foreach(name fuzz_scenario fuzz_particle_csv fuzz_overrides fuzz_field_map fuzz_analyze_inputs)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE electrodem::io electrodem_warnings)
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endforeach()
