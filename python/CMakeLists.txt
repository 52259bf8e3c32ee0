# The Python module `electrodem`: python/electrodem_module.cpp, built
# into ${PROJECT_BINARY_DIR}/python/ (PYTHONPATH=build/release/python; docs/python.md).
pybind11_add_module(electrodem_python MODULE NO_EXTRAS electrodem_module.cpp)
set_target_properties(electrodem_python PROPERTIES OUTPUT_NAME electrodem
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
target_link_libraries(electrodem_python PRIVATE electrodem::driver electrodem_warnings)
# A shared module needs position-independent code in the static libraries it links.
# -fno-semantic-interposition keeps the inlining of -fPIE (Debian's default), so the CLI and
# the tests run the same code as without the module.
set(electrodem_python_libs electrodem_core electrodem_io electrodem_render electrodem_driver)
if(TARGET electrodem_parallel) # the driver links it when MPI is built
  list(APPEND electrodem_python_libs electrodem_parallel)
endif()
set_target_properties(${electrodem_python_libs} PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  foreach(lib IN LISTS electrodem_python_libs)
    target_compile_options(${lib} PRIVATE -fno-semantic-interposition)
  endforeach()
endif()
