find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per test file (a file that fails to compile breaks only itself), discovered
# into ctest with the folder's name as label: `ctest -L unit`, `ctest -L physics`.
function(electrodem_test_folder folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  foreach(src IN LISTS sources)
    get_filename_component(stem ${src} NAME_WE)
    set(target ${folder}_${stem})
    add_executable(${target} ${src})
    target_link_libraries(${target} PRIVATE electrodem::core electrodem::io electrodem::render
                          electrodem::driver GTest::gtest_main
                          electrodem_warnings)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    # One OpenMP thread per test: ctest runs tests side by side (-j), and two tests of two
    # spinning threads each on 2 cores run 10x slower. The threading tests set their own
    # thread counts (omp_set_num_threads), and results do not depend on the count.
    gtest_discover_tests(${target} TEST_PREFIX "${folder}." PROPERTIES LABELS ${folder}
                         ENVIRONMENT_MODIFICATION "OMP_NUM_THREADS=set:1"
                         DISCOVERY_TIMEOUT 60)
    list(APPEND folder_targets ${target})
  endforeach()
  # `cmake --build ... --target electrodem_unit_tests` builds only what `ctest -L unit` runs
  # (.ci/run's sanitizer pass: not the app, the Python module or the physics tests).
  add_custom_target(electrodem_${folder}_tests DEPENDS ${folder_targets})
endfunction()

electrodem_test_folder(unit)
electrodem_test_folder(physics)

# Every physics test again under each implicit-solver option: the same executables,
# with ELECTRODEM_TEST_SOLVER naming the option (tests/support/solver_variant.hpp), as
# physics[VARIANT].Suite.Test with the label solver_variants (`ctest -L solver_variants`).
set(ELECTRODEM_SOLVER_VARIANTS paper anderson+extrapolated jacobi+anderson+explicit
    coloured+anderson+extrapolated pi)
# Only the files that build an implicit integrator through testImplicitParams() run again.
file(GLOB physics_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp)
foreach(src IN LISTS physics_sources)
  file(STRINGS ${src} uses_variant REGEX "testImplicitParams\\(\\)")
  if(NOT uses_variant)
    continue()
  endif()
  get_filename_component(stem ${src} NAME_WE)
  foreach(variant IN LISTS ELECTRODEM_SOLVER_VARIANTS)
    gtest_discover_tests(physics_${stem} TEST_PREFIX "physics[${variant}]."
                         PROPERTIES LABELS solver_variants
                                    ENVIRONMENT "ELECTRODEM_TEST_SOLVER=${variant}"
                                    ENVIRONMENT_MODIFICATION "OMP_NUM_THREADS=set:1"
                         DISCOVERY_TIMEOUT 60)
  endforeach()
endforeach()

# docs/scenario.md's key tables are generated from the schema: regenerate and compare.
add_test(NAME docs.scenario_keys
         COMMAND electrodem_scenario_doc --check ${PROJECT_SOURCE_DIR}/docs/scenario.md)
set_tests_properties(docs.scenario_keys PROPERTIES LABELS docs)

# The layering rules (scripts/check_layers.py; the build runs it too): the tree keeps them,
# and the check fails on a forbidden include, naming it.
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_test(NAME docs.layering COMMAND ${Python3_EXECUTABLE}
         ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${PROJECT_SOURCE_DIR})
add_test(NAME docs.layering_forbidden_include
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/layering/forbidden_include.sh ${Python3_EXECUTABLE}
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/layering_forbidden)
set_tests_properties(docs.layering docs.layering_forbidden_include PROPERTIES LABELS docs)

# Every function in src/ under 150 lines (scripts/check_function_size.sh, clang-tidy's
# readability-function-size), and the check fails on a long function, naming it.
add_test(NAME docs.function_size
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_function_size.sh ${PROJECT_BINARY_DIR})
add_test(NAME docs.function_size_fails
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/docs/function_size_fails.sh ${PROJECT_SOURCE_DIR}
                 ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_BINARY_DIR}/function_size_fails)
set_tests_properties(docs.function_size docs.function_size_fails PROPERTIES LABELS docs)

# Every relative link and image of the Markdown files resolves.
add_test(NAME docs.links COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/docs/links.py
                                 ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.links PROPERTIES LABELS docs)

# The repository stands on its own: no tracked file cites the specification outside
# docs/model.md, a folder beside the repository, a machine's absolute path or an issue number.
add_test(NAME docs.self_contained
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/docs/self_contained.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(docs.self_contained PROPERTIES LABELS docs)

# Every shipped scenario through the CLI, shortened (label cli).
if(TARGET electrodem)
  add_test(NAME cli.scenario_switch
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/scenario_switch.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios)
  set_tests_properties(cli.scenario_switch PROPERTIES LABELS cli)
  add_test(NAME cli.options
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/options.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/options)
  set_tests_properties(cli.options PROPERTIES LABELS cli)
  add_test(NAME cli.checkpoint
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/checkpoint.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/checkpoint)
  set_tests_properties(cli.checkpoint PROPERTIES LABELS cli TIMEOUT 300)
  # Induction charging: the lift-off fields of the closed forms, with and without images.
  add_test(NAME cli.liftoff
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/liftoff.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/liftoff)
  set_tests_properties(cli.liftoff PROPERTIES LABELS cli TIMEOUT 300)
  # [[feed]]: the feed's columns and counts, --resume bit for bit, a bad key.
  add_test(NAME cli.feed
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/feed.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/feed)
  set_tests_properties(cli.feed PROPERTIES LABELS cli TIMEOUT 300)
  add_test(NAME cli.failures
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/failures.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/failures)
  set_tests_properties(cli.failures PROPERTIES LABELS cli TIMEOUT 300)
  # The hardening reproductions on the CLI side: the folder lock, resume checks, signals from the
  # first instant, SIGPIPE/SIGXFSZ, stale temporaries, honest exit codes.
  add_test(NAME cli.hardening
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/hardening.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/hardening)
  set_tests_properties(cli.hardening PROPERTIES LABELS cli TIMEOUT 300)
  # Resource limits and allocation failure: estimates refused before allocating, ulimit -v and
  # -n, a feed's huge count_rate, TMPDIR missing, unwritable or full (docs/failures.md).
  add_test(NAME cli.resources
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/resources.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/resources)
  set_tests_properties(cli.resources PROPERTIES LABELS cli TIMEOUT 300)
  # [domain] on_exit = "error" | "remove" and periodic: lost particles, ids, resume.
  add_test(NAME cli.on_exit
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/on_exit.sh $<TARGET_FILE:electrodem>
                   ${CMAKE_CURRENT_BINARY_DIR}/cli/on_exit)
  set_tests_properties(cli.on_exit PROPERTIES LABELS cli TIMEOUT 300)
  # `electrodem analyze`: analysis.json against run.json, frames, boxes, bad input.
  add_test(NAME cli.analyze
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/analyze.sh $<TARGET_FILE:electrodem>
                   ${CMAKE_CURRENT_BINARY_DIR}/cli/analyze)
  set_tests_properties(cli.analyze PROPERTIES LABELS cli TIMEOUT 300)
  # electrodem sweep: grid, jobs, skip, resume, a failing point, emit and collect.
  add_test(NAME cli.sweep
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/sweep.sh $<TARGET_FILE:electrodem>
                   ${CMAKE_CURRENT_BINARY_DIR}/cli/sweep)
  set_tests_properties(cli.sweep PROPERTIES LABELS cli TIMEOUT 300)
  # The run driver's outputs, byte for byte as the CLI's before it.
  # electrodem check's cost estimate: particles, pairs, steps, wall time; fast.
  add_test(NAME cli.check_cost
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_cost.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/check_cost)
  set_tests_properties(cli.check_cost PROPERTIES LABELS cli TIMEOUT 120)

  add_test(NAME cli.seeds
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/seeds.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios)
  set_tests_properties(cli.seeds PROPERTIES LABELS cli TIMEOUT 300)

  # Warnings with their cause and the keys to change.
  add_test(NAME cli.warnings
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/warnings.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/warnings)
  set_tests_properties(cli.warnings PROPERTIES LABELS cli TIMEOUT 120)
  # walls.vtp: the walls for ParaView.
  add_test(NAME cli.walls
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/walls.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/walls)
  set_tests_properties(cli.walls PROPERTIES LABELS cli TIMEOUT 120)
  # The whole scene for ParaView (frames, nozzle, field map, state script) in every
  # vtk_format, read back with VTK's own XML readers.
  add_test(NAME cli.paraview
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/paraview.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/paraview)
  set_tests_properties(cli.paraview PROPERTIES LABELS cli TIMEOUT 120)

  # The deposited fraction against the applied field.
  add_test(NAME cli.deposit_field
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/deposit_field.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/deposit_field)
  set_tests_properties(cli.deposit_field PROPERTIES LABELS cli TIMEOUT 120)

  add_test(NAME cli.folders
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/folders.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/folders)
  set_tests_properties(cli.folders PROPERTIES LABELS cli TIMEOUT 120)
  add_test(NAME cli.frame_times
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/frame_times.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/frame_times)
  set_tests_properties(cli.frame_times PROPERTIES LABELS cli TIMEOUT 120)
  add_test(NAME cli.byte_identical
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/byte_identical.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/cli/byte_identical)
  set_tests_properties(cli.byte_identical PROPERTIES LABELS cli TIMEOUT 300)
  # Every class of bad input of docs/bad_input.md: exit 2 and a message naming the file.
  add_test(NAME cli.bad_inputs
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/bad_inputs.sh $<TARGET_FILE:electrodem>
                   ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs ${CMAKE_CURRENT_BINARY_DIR}/cli/bad_inputs)
  set_tests_properties(cli.bad_inputs PROPERTIES LABELS cli TIMEOUT 600)
  # Every shipped scenario, checked and run briefly: 3 ms of simulated time, or the
  # scenario's own length below where its step makes 3 ms long (dry_electrode.toml, at
  # micrometre scale, takes 7 ns steps: 50 us is 7143 steps, its first particles in flight).
  set(cli_scenario_duration_dry_electrode 5e-5)
  file(GLOB scenario_files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/*.toml)
  foreach(scn IN LISTS scenario_files)
    get_filename_component(stem ${scn} NAME_WE)
    set(duration 0.003)
    if(DEFINED cli_scenario_duration_${stem})
      set(duration ${cli_scenario_duration_${stem}})
    endif()
    add_test(NAME cli.${stem}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_scenario.sh $<TARGET_FILE:electrodem>
                     ${scn} ${CMAKE_CURRENT_BINARY_DIR}/cli/${stem} ${duration})
    set_tests_properties(cli.${stem} PROPERTIES LABELS cli TIMEOUT 300)
  endforeach()
endif()

# The Python module's pytest suite (python/tests; label python), run with the interpreter the
# module was built for, the module's folder on PYTHONPATH and the CLI for comparisons.
if(TARGET electrodem_python)
  set(python_test_env "PYTHONPATH=path_list_prepend:$<TARGET_FILE_DIR:electrodem_python>"
      "OMP_NUM_THREADS=set:1" "MPLBACKEND=set:Agg" "PYTHONDONTWRITEBYTECODE=set:1")
  if(TARGET electrodem)
    list(APPEND python_test_env "ELECTRODEM_CLI=set:$<TARGET_FILE:electrodem>")
  endif()
  add_test(NAME python.pytest
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
                   ${PROJECT_SOURCE_DIR}/python/tests
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(python.pytest PROPERTIES LABELS python TIMEOUT 120
                       ENVIRONMENT_MODIFICATION "${python_test_env}")
endif()

# The MPI building blocks (src/parallel, docs/parallel.md), label mpi: each test program on
# 1, 2, 3 and 4 ranks (--oversubscribe: more ranks than cores). Skipped when ELECTRODEM_MPI
# is off.
if(ELECTRODEM_MPI)
  set(electrodem_mpirun_flags)
  execute_process(COMMAND ${MPIEXEC_EXECUTABLE} --version OUTPUT_VARIABLE electrodem_mpiexec_version
                  ERROR_QUIET)
  if(electrodem_mpiexec_version MATCHES "Open MPI|OpenRTE")
    # Open MPI refuses root (CI containers) and more ranks than cores without these.
    set(electrodem_mpirun_flags --allow-run-as-root --oversubscribe)
  endif()
  file(GLOB mpi_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpi/*.cpp)
  set(mpi_targets)
  foreach(src IN LISTS mpi_sources)
    get_filename_component(stem ${src} NAME_WE)
    set(target mpi_${stem})
    add_executable(${target} ${src} ${CMAKE_CURRENT_SOURCE_DIR}/mpi/support/mpi_main.cpp)
    target_link_libraries(${target} PRIVATE electrodem::parallel electrodem::io GTest::gtest
                          electrodem_warnings)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    foreach(np 1 2 3 4)
      add_test(NAME mpi.${stem}.np${np}
               COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np}
                       ${electrodem_mpirun_flags} ${MPIEXEC_PREFLAGS} $<TARGET_FILE:${target}>
                       ${MPIEXEC_POSTFLAGS})
      set_tests_properties(mpi.${stem}.np${np} PROPERTIES LABELS mpi TIMEOUT 300
                           PROCESSORS ${np} ENVIRONMENT "OMP_NUM_THREADS=1")
    endforeach()
    list(APPEND mpi_targets ${target})
  endforeach()
  add_custom_target(electrodem_mpi_tests DEPENDS ${mpi_targets})
  # `mpirun -np N electrodem run`: the files of one process, byte for byte.
  add_test(NAME mpi.cli_run
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/cli_run.sh $<TARGET_FILE:electrodem>
                   ${PROJECT_SOURCE_DIR}/scenarios ${CMAKE_CURRENT_BINARY_DIR}/mpi/cli_run
                   ${MPIEXEC_EXECUTABLE} ${electrodem_mpirun_flags})
  set_tests_properties(mpi.cli_run PROPERTIES LABELS mpi TIMEOUT 600 PROCESSORS 2)
else()
  add_test(NAME mpi.skipped COMMAND ${CMAKE_COMMAND} -E echo
           "ELECTRODEM_MPI is off: the MPI tests are not built")
  set_tests_properties(mpi.skipped PROPERTIES LABELS mpi DISABLED TRUE)
endif()
