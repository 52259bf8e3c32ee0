find_package(benchmark REQUIRED)
add_executable(electrodem_bench bench_core.cpp bench_near_field.cpp bench_coulomb.cpp bench_laws.cpp bench_feed.cpp)
target_link_libraries(electrodem_bench PRIVATE electrodem::core benchmark::benchmark
                      electrodem_warnings)

# Integrator variants over one window of a scenario (BENCHMARKS.md).
add_executable(electrodem_solver_window solver_window.cpp)
target_link_libraries(electrodem_solver_window PRIVATE electrodem::core electrodem::io
                      electrodem_warnings)

# Strong scaling of a distributed run over MPI ranks (BENCHMARKS.md "MPI").
if(ELECTRODEM_MPI)
  add_executable(electrodem_mpi_scaling mpi_scaling.cpp)
  target_link_libraries(electrodem_mpi_scaling PRIVATE electrodem::parallel electrodem::io
                        electrodem_warnings)
endif()

# The Ewald slab sum on a random slab, for bench/ewald_lammps.sh (BENCHMARKS.md).
add_executable(electrodem_ewald_slab ewald_slab.cpp)
target_link_libraries(electrodem_ewald_slab PRIVATE electrodem::core electrodem_warnings)
