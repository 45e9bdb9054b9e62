# unfold_assimp and unfold-decode: the only code that links assimp (Debian's libassimp-dev 5.2).
# unfold-decode is the sandbox's child process (solver/scene); the CLI and the server never load
# assimp themselves. Without assimp installed, neither is built and the assimp formats are
# refused with a message saying the decoder is missing.
find_package(assimp QUIET)
if(NOT assimp_FOUND)
  message(STATUS "assimp not found: unfold-decode is not built (FBX, COLLADA, 3DS, ... refused)")
  return()
endif()
add_library(unfold_assimp STATIC src/assimp_import.cc)
target_include_directories(unfold_assimp PUBLIC include)
target_link_libraries(unfold_assimp PUBLIC unfold_scene PRIVATE assimp::assimp unfold_warnings)
if(UNFOLD_SANITIZE)
  # UBSan's vptr check cannot see the dynamic type of assimp's classes (their type info lives in
  # the uninstrumented libassimp): "IOSystem.hpp:241: ... object has invalid vptr" on our own
  # IOSystem subclass, a false positive. The other checks stay on.
  target_compile_options(unfold_assimp PRIVATE -fno-sanitize=vptr)
endif()
add_executable(unfold-decode decode_main.cc)
target_link_libraries(unfold-decode PRIVATE unfold_assimp unfold_scene unfold_warnings)
