# Solver tests reach into solver/src for the internal stages (gradient checks, structure).
set(solver_test_libs unfold_solver unfold_io Eigen3::Eigen CHOLMOD::CHOLMOD)
unfold_add_test(energy_gradient_test SOURCES energy_gradient_test.cc LIBS ${solver_test_libs})
unfold_add_test(proposition1_test SOURCES proposition1_test.cc LIBS ${solver_test_libs})
unfold_add_test(known_maps_test SOURCES known_maps_test.cc LIBS ${solver_test_libs})
unfold_add_test(disk_meshes_test SOURCES disk_meshes_test.cc LIBS ${solver_test_libs})
unfold_add_test(two_level_test SOURCES two_level_test.cc LIBS ${solver_test_libs})
unfold_add_test(telescoped_test SOURCES telescoped_test.cc LIBS ${solver_test_libs})
unfold_add_test(openmp_threads_test SOURCES openmp_threads_test.cc LIBS ${solver_test_libs} unfold_platform)
foreach(t energy_gradient_test proposition1_test known_maps_test disk_meshes_test two_level_test telescoped_test
    openmp_threads_test)
  target_include_directories(${t} PRIVATE ${CMAKE_SOURCE_DIR}/solver/src)
endforeach()
# The executables' malloc settings (unfold_platform).
unfold_add_test(allocator_test SOURCES allocator_test.cc LIBS unfold_platform)
