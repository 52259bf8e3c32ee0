# The command-line front end (issue #3).
find_package(CLI11 REQUIRED)
execute_process(COMMAND git rev-parse --short HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE electrodem_git_commit OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT electrodem_git_commit)
  set(electrodem_git_commit "unknown")
endif()
add_executable(electrodem electrodem/main.cpp)
target_link_libraries(electrodem PRIVATE electrodem::io electrodem::render CLI11::CLI11
                      electrodem_warnings)
target_compile_definitions(electrodem PRIVATE ELECTRODEM_VERSION="${PROJECT_VERSION}"
                           ELECTRODEM_GIT_COMMIT="${electrodem_git_commit}")
