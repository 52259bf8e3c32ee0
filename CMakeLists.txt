cmake_minimum_required(VERSION 3.25)
project(electrodem VERSION 0.1.0 LANGUAGES CXX)

option(ELECTRODEM_BUILD_TESTS "Build the GoogleTest suite" OFF)
option(ELECTRODEM_BUILD_BENCH "Build the Google Benchmark micro-benchmarks" OFF)
option(ELECTRODEM_WERROR "Treat warnings as errors" OFF)
option(ELECTRODEM_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang; preset fuzz)" OFF)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Warnings travel through an interface target so every project target gets the same set.
add_library(electrodem_warnings INTERFACE)
target_compile_options(electrodem_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${ELECTRODEM_WERROR}>:-Werror>)

# The core: physics, solver, interaction lists. No I/O; its one third-party dependency is
# Eigen (header-only), for the small least-squares solve of Anderson acceleration and the
# sparse conjugate gradients of the conductivity analysis.
add_library(electrodem_core
  src/core/exact_sum.cpp
  src/geometry/shapes.cpp
  src/state/species.cpp
  src/state/particles.cpp
  src/force/force_model.cpp
  src/force/field_map.cpp
  src/force/force_field.cpp
  src/force/pair_history.cpp
  src/force/ewald_slab.cpp
  src/neighbor/cell_order.cpp
  src/neighbor/neighbor_list.cpp
  src/neighbor/interactions.cpp
  src/neighbor/colouring.cpp
  src/neighbor/mirror_entries.cpp
  src/neighbor/multipole_tree.cpp
  src/integrate/step_controller.cpp
  src/integrate/implicit_staggered.cpp
  src/integrate/anderson.cpp
  src/integrate/velocity_verlet.cpp
  src/system/system.cpp
  src/sim/nozzle_path.cpp
  src/sim/feed.cpp
  src/sim/run.cpp
  src/sim/domain.cpp
  src/sim/observables.cpp
  src/sim/deposit.cpp
  src/sim/map_window.cpp
  src/sim/line_metrics.cpp
  src/sim/conductivity.cpp
  src/sim/cluster_tracking.cpp
  src/sim/impacts.cpp
  src/sim/snapshot.cpp
  src/sim/diagnose.cpp
  src/sim/charging.cpp
  src/packing/rsa_packing.cpp)
add_library(electrodem::core ALIAS electrodem_core)
# The layering rules of ARCHITECTURE.md, checked before the core compiles: a forbidden
# include fails the build with its file, line and rule (scripts/check_layers.py). Debian's
# /usr/bin/python3 first, as for the Python module below (a pyenv python3 earlier on PATH
# lacks pytest and NumPy): the first find_package fixes the interpreter for the whole build.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter REQUIRED)
file(GLOB_RECURSE electrodem_layered_sources CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/*.cpp ${PROJECT_SOURCE_DIR}/include/*.hpp
     ${PROJECT_SOURCE_DIR}/apps/*.cpp ${PROJECT_SOURCE_DIR}/python/*.cpp)
add_custom_command(
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/layering.ok
  COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${PROJECT_SOURCE_DIR}
  COMMAND ${CMAKE_COMMAND} -E touch ${CMAKE_CURRENT_BINARY_DIR}/layering.ok
  DEPENDS ${PROJECT_SOURCE_DIR}/scripts/check_layers.py ${electrodem_layered_sources}
  COMMENT "Checking the layering rules (scripts/check_layers.py)")
add_custom_target(electrodem_layering DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/layering.ok)
add_dependencies(electrodem_core electrodem_layering)
target_include_directories(electrodem_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
# Threads (OpenMP): force evaluation, list builds and Jacobi sweeps; OMP_NUM_THREADS picks
# the count. Results do not depend on it (each particle's sum runs in a fixed order).
find_package(OpenMP REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
target_link_libraries(electrodem_core PUBLIC OpenMP::OpenMP_CXX PRIVATE electrodem_warnings
                      Eigen3::Eigen)

# The MPI building blocks of domain decomposition (docs/parallel.md): partition (Zoltan),
# migration, halo selection and exchange, reproducible reductions. On by default when MPI
# and Zoltan are found (off in the fuzz build: no fuzz target uses it); the core and
# every front end build without them.
set(electrodem_mpi_default OFF)
if(NOT ELECTRODEM_BUILD_FUZZ)
  find_package(MPI COMPONENTS CXX QUIET)
  find_package(Zoltan CONFIG QUIET)
  if(MPI_CXX_FOUND AND Zoltan_FOUND)
    set(electrodem_mpi_default ON)
  endif()
endif()
option(ELECTRODEM_MPI "Build the MPI domain-decomposition library (MPI and Zoltan)"
       ${electrodem_mpi_default})
if(ELECTRODEM_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  find_package(Zoltan CONFIG REQUIRED)
  message(STATUS "ELECTRODEM_MPI: ON (MPI ${MPI_CXX_VERSION} and Zoltan found)")
  add_library(electrodem_parallel src/parallel/partition.cpp src/parallel/migrate.cpp
                                  src/parallel/halo.cpp src/parallel/reduce.cpp
                                  src/parallel/decomposition.cpp src/parallel/observe.cpp
                                  src/parallel/distributed_run.cpp)
  add_library(electrodem::parallel ALIAS electrodem_parallel)
  target_include_directories(electrodem_parallel PUBLIC ${PROJECT_SOURCE_DIR}/include)
  # Zoltan's headers as system headers: their warnings are not ours.
  target_include_directories(electrodem_parallel SYSTEM PRIVATE ${Zoltan_INCLUDE_DIRS}
                             ${Zoltan_TPL_INCLUDE_DIRS})
  target_link_libraries(electrodem_parallel PUBLIC electrodem::core MPI::MPI_CXX
                        PRIVATE ${Zoltan_LIBRARIES} ${Zoltan_TPL_LIBRARIES} electrodem_warnings)
else()
  if(electrodem_mpi_default)
    message(STATUS "ELECTRODEM_MPI: OFF (by request; MPI and Zoltan were found)")
  elseif(ELECTRODEM_BUILD_FUZZ)
    message(STATUS "ELECTRODEM_MPI: OFF (fuzz build)")
  else()
    message(STATUS "ELECTRODEM_MPI: OFF (MPI or Zoltan not found; libopenmpi-dev, "
                   "libtrilinos-zoltan-dev and libptscotch-dev provide them)")
  endif()
endif()

# The I/O layer on top of the core: scenario files (TOML) and output files.
find_package(tomlplusplus REQUIRED)
if(ELECTRODEM_BUILD_FUZZ)
  # The fuzz build compiles toml++ from its headers (TOML_HEADER_ONLY=1; its ABI namespace
  # differs, so nothing clashes with the shared library) so that the TOML parser itself is
  # instrumented: coverage guides the fuzzer through it and ASan/UBSan check it.
  add_library(electrodem_toml INTERFACE)
  get_target_property(electrodem_toml_include tomlplusplus::tomlplusplus
                      INTERFACE_INCLUDE_DIRECTORIES)
  target_include_directories(electrodem_toml SYSTEM INTERFACE ${electrodem_toml_include})
  # toml++'s own debug assertions are off, as in every release build (NDEBUG): one of them
  # (parse_key, on a NUL byte where a key starts) fires on input that its parser then
  # rejects cleanly with a syntax error (fuzz/corpus/scenario/crash_toml_nul_key.toml).
  # TOML_ASSERT(x) becomes (void)(x): evaluated, never aborting.
  target_compile_definitions(electrodem_toml INTERFACE TOML_HEADER_ONLY=1 "TOML_ASSERT=(void)")
  set(electrodem_toml_target electrodem_toml)
else()
  set(electrodem_toml_target tomlplusplus::tomlplusplus)
endif()
add_library(electrodem_io
  src/io/scenario/nesting.cpp
  src/io/scenario/schema_particles.cpp
  src/io/scenario/schema_model.cpp
  src/io/scenario/schema_run.cpp
  src/io/scenario/reader.cpp
  src/io/scenario/overrides.cpp
  src/io/scenario/builder.cpp
  src/io/laws.cpp
  src/io/schema_doc.cpp
  src/io/particle_csv.cpp
  src/io/field_map_reader.cpp
  src/io/input_file.cpp
  src/io/files.cpp
  src/io/output/series.cpp
  src/io/output/vtp.cpp
  src/io/output/vtk_xml.cpp
  src/io/output/run_record.cpp
  src/io/output/analysis.cpp
  src/io/tracking_output.cpp
  src/io/checkpoint.cpp
  src/io/output_folder.cpp
  src/io/saved_run.cpp
  src/io/stl.cpp
  src/io/resources.cpp
  src/io/units.cpp
  src/io/suggest.cpp
)
add_library(electrodem::io ALIAS electrodem_io)
target_include_directories(electrodem_io PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(electrodem_io PUBLIC electrodem::core PRIVATE ${electrodem_toml_target}
                      electrodem_warnings)
if(ELECTRODEM_BUILD_FUZZ)
  # toml++ 3.3 (Debian 12) reaches __builtin_unreachable() in
  # is_non_ascii_horizontal_whitespace() for some non-ASCII characters where whitespace may
  # follow, e.g. "0.\u0462" (upstream marzer/tomlplusplus#190 and #295, fixed by PR #305; found
  # again by fuzz_scenario: fuzz/corpus/scenario/crash_toml_unreachable_nonascii.toml). The
  # release build (Debian's library) reports a syntax error there. UBSan's unreachable check
  # is off for the I/O library so fuzzing goes on past it; our code has no unreachable().
  target_compile_options(electrodem_io PRIVATE -fno-sanitize=unreachable)
endif()

# docs/scenario.md's key tables, generated from the scenario schema (checked by ctest).
add_executable(electrodem_scenario_doc apps/scenario_doc/main.cpp)
target_link_libraries(electrodem_scenario_doc PRIVATE electrodem::io electrodem_warnings)

# Pictures (Cairo): frames of shaded spheres and montages, on top of the core.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# Plots of the time series: PLplot through pkg-config (Debian's PLplot CMake config is broken:
# it wants the Tcl bindings). scripts/install-deps.sh installs the pngcairo driver it draws with.
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++)
add_library(electrodem_render src/render/frame_render.cpp src/render/frame_decor.cpp
                             src/render/plots.cpp)
add_library(electrodem::render ALIAS electrodem_render)
target_include_directories(electrodem_render PUBLIC ${PROJECT_SOURCE_DIR}/include)
# PNGs go through the output layer's atomic writer (unique temporary names, no partial file).
target_link_libraries(electrodem_render PUBLIC electrodem::core PRIVATE electrodem::io
                      PkgConfig::CAIRO PkgConfig::PLPLOT electrodem_warnings)

# The run driver: a scenario run into its output folder (files, checkpoints,
# resume, exit codes) for every front end, the CLI and the Python module; above io and render.
execute_process(COMMAND git rev-parse --short HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE electrodem_git_commit OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT electrodem_git_commit)
  set(electrodem_git_commit "unknown")
endif()
add_library(electrodem_driver src/driver/run_session.cpp src/driver/analyze.cpp
                              src/driver/processes.cpp
                              src/driver/sweep.cpp src/driver/threads.cpp
                              src/driver/cost.cpp)
# The run's outputs, one file each (src/driver/outputs/output_channel.hpp): every file of the
# folder, so that a new output is its file and its entry in outputs.cpp, nothing here.
file(GLOB electrodem_output_sources CONFIGURE_DEPENDS
     ${PROJECT_SOURCE_DIR}/src/driver/outputs/*.cpp)
target_sources(electrodem_driver PRIVATE ${electrodem_output_sources})
add_library(electrodem::driver ALIAS electrodem_driver)
target_include_directories(electrodem_driver PUBLIC ${PROJECT_SOURCE_DIR}/include)
# nlohmann_json: the sweep reads run.json and its manifest back (src/driver/sweep.cpp).
find_package(nlohmann_json REQUIRED)
target_link_libraries(electrodem_driver PUBLIC electrodem::io electrodem::render
                      PRIVATE nlohmann_json::nlohmann_json electrodem_warnings)
# `mpirun electrodem run` (docs/parallel.md): the driver runs on the decomposition when MPI
# is built; without it a launch on several ranks is refused.
if(ELECTRODEM_MPI)
  target_link_libraries(electrodem_driver PRIVATE electrodem::parallel)
  target_compile_definitions(electrodem_driver PRIVATE ELECTRODEM_HAVE_MPI=1)
endif()
# run.json records them; the CLI's --version shows the version (PUBLIC).
target_compile_definitions(electrodem_driver PUBLIC ELECTRODEM_VERSION="${PROJECT_VERSION}"
                           PRIVATE ELECTRODEM_GIT_COMMIT="${electrodem_git_commit}")

option(ELECTRODEM_BUILD_APPS "Build the example programs" ON)
if(ELECTRODEM_BUILD_APPS)
  add_subdirectory(apps)
endif()

# The Python module (python/, docs/python.md): on by default when pybind11 and a
# Python 3 with its headers are found. Debian's /usr/bin/python3 is preferred (it has NumPy
# and pytest from Debian's packages; a python3 earlier on PATH, e.g. pyenv's, may not):
# -DPython3_EXECUTABLE=... picks another. Off for sanitizer and fuzz builds (the module
# would need the sanitizer runtime preloaded into the interpreter).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
set(electrodem_python_default OFF)
if(NOT ELECTRODEM_BUILD_FUZZ AND NOT CMAKE_CXX_FLAGS MATCHES "-fsanitize")
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)
    if(pybind11_FOUND)
      set(electrodem_python_default ON)
    endif()
  endif()
endif()
option(ELECTRODEM_BUILD_PYTHON "Build the Python module (pybind11)" ${electrodem_python_default})
if(ELECTRODEM_BUILD_PYTHON)
  find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  add_subdirectory(python)
endif()

if(ELECTRODEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(ELECTRODEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(ELECTRODEM_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
