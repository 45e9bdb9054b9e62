cmake_minimum_required(VERSION 3.22)
project(unfold VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)

option(UNFOLD_BUILD_TESTS "Build the GoogleTest suite" ON)
option(UNFOLD_BUILD_BENCH "Build benchmarks (needs CGAL)" OFF)
option(UNFOLD_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(UNFOLD_WERROR "Treat warnings as errors on project code" ON)

# The tests run over tests/data (in the repository) and, when this folder exists, over the larger
# optional corpus it names (by default ../shared/meshes beside the checkout), read in place.
set(UNFOLD_TEST_DATA "${CMAKE_SOURCE_DIR}/tests/data")
set(UNFOLD_MESH_DIR "${CMAKE_SOURCE_DIR}/../shared/meshes" CACHE PATH "Optional larger test corpus")
if(UNFOLD_BUILD_TESTS AND NOT IS_DIRECTORY "${UNFOLD_MESH_DIR}")
  message(STATUS "Optional test corpus UNFOLD_MESH_DIR=${UNFOLD_MESH_DIR} is absent: tests run on tests/data only")
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(CHOLMOD REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

# Warnings (and -Werror) apply to project targets only, through this interface target.
add_library(unfold_warnings INTERFACE)
target_compile_options(unfold_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow=local
                       -Wno-deprecated-declarations)
if(UNFOLD_WERROR)
  target_compile_options(unfold_warnings INTERFACE -Werror)
endif()
if(UNFOLD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(solver)
foreach(part solver/scene solver/assimp solver/io solver/json solver/uvimage solver/gltf solver/voxel solver/platform solver/cli server)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

if(UNFOLD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(UNFOLD_BUILD_BENCH)
  add_subdirectory(bench)
endif()
