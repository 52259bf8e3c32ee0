find_package(benchmark REQUIRED)
add_executable(electrodem_bench bench_core.cpp bench_near_field.cpp bench_laws.cpp)
target_link_libraries(electrodem_bench PRIVATE electrodem::core benchmark::benchmark
                      electrodem_warnings)
