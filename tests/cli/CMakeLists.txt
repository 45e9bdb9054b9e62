# Runs the built `unfold` binary as a child process (the acceptance tests of the CLI).
unfold_add_test(cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json util)
add_dependencies(cli_test unfold)
# The progress line's text (solver/cli/progress.cc, built into the test).
unfold_add_test(progress_line_test SOURCES progress_line_test.cc ${CMAKE_SOURCE_DIR}/solver/cli/progress.cc
                LIBS unfold_solver)
target_include_directories(progress_line_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/cli)
