# The command-line front end: a thin shell over the run driver.
find_package(CLI11 REQUIRED)
add_executable(electrodem electrodem/main.cpp)
target_link_libraries(electrodem PRIVATE electrodem::driver CLI11::CLI11 electrodem_warnings)
