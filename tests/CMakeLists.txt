find_package(GTest REQUIRED)
include(GoogleTest)

# electrodem_test(NAME LABEL sources...): one executable per file group, discovered into ctest
# with a label (unit | physics) so `ctest -L physics` runs the closed-form physics checks.
function(electrodem_test name label)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE electrodem::core GTest::gtest_main electrodem_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} PROPERTIES LABELS ${label} DISCOVERY_TIMEOUT 60)
endfunction()

file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
file(GLOB physics_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/physics/*.cpp)
electrodem_test(electrodem_unit_tests unit ${unit_sources})
electrodem_test(electrodem_physics_tests physics ${physics_sources})
