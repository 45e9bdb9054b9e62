# unfold_json: ParameterizeOptions <-> JSON and Parameterization -> stats JSON.
# Shared by the CLI and the HTTP server: pure conversion, no I/O, no threads.
add_library(unfold_json src/options_json.cc src/atlas_json.cc src/repack_json.cc src/bounded_json.cc)
target_include_directories(unfold_json PUBLIC include)
target_link_libraries(unfold_json
  PUBLIC unfold_solver nlohmann_json::nlohmann_json
  PRIVATE unfold_warnings)
