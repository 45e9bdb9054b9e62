find_package(GTest REQUIRED)
include(GoogleTest)

# unfold_add_test(NAME SOURCES... [LIBS libs...]): one gtest executable, tests discovered by ctest.
function(unfold_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} unfold_warnings GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE UNFOLD_MESH_DIR="${UNFOLD_MESH_DIR}"
                             UNFOLD_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
                             UNFOLD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

# One folder per area; each folder's CMakeLists.txt calls unfold_add_test.
foreach(area solver io json scene gltf cli metrics server atlas digital uvimage web)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/CMakeLists.txt)
    add_subdirectory(${area})
  endif()
endforeach()
