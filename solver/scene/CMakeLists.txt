# unfold_scene: the neutral scene (what the decoder child returns), its message format and the
# sandbox that runs the decoder as a child process. No assimp here (solver/assimp has it), no
# Eigen, JSON or threads.
add_library(unfold_scene src/scene_message.cc src/decode_sandbox.cc src/assimp_formats.cc)
target_include_directories(unfold_scene PUBLIC include)
target_link_libraries(unfold_scene PUBLIC unfold_solver PRIVATE unfold_warnings)
if(UNFOLD_BUILD_FUZZERS)
  target_compile_options(unfold_scene PRIVATE -fsanitize=fuzzer-no-link)
endif()
