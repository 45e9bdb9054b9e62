# The atlas path: repair, charts, packing (unfold/atlas.h), with independent layout checks.
unfold_add_test(atlas_test SOURCES atlas_test.cc LIBS unfold_solver unfold_io unfold_json)

# bench/atlas_vs_xatlas.sh measures both tools' glTF outputs with this one program.
add_executable(atlas_measure ${CMAKE_SOURCE_DIR}/bench/atlas_measure.cc)
target_include_directories(atlas_measure PRIVATE ${CMAKE_SOURCE_DIR}/solver/gltf/src)
target_link_libraries(atlas_measure PRIVATE unfold_gltf unfold_solver unfold_warnings)
