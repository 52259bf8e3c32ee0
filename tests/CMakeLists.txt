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
    target_link_libraries(${target} PRIVATE electrodem::core electrodem::io GTest::gtest_main
                          electrodem_warnings)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    gtest_discover_tests(${target} TEST_PREFIX "${folder}." PROPERTIES LABELS ${folder}
                         DISCOVERY_TIMEOUT 60)
  endforeach()
endfunction()

electrodem_test_folder(unit)
electrodem_test_folder(physics)
