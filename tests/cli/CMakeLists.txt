# Runs the built `unfold` binary as a child process (the acceptance tests of the CLI).
unfold_add_test(cli_test SOURCES cli_test.cc LIBS nlohmann_json::nlohmann_json util)
add_dependencies(cli_test unfold)
