# Digital surfaces: surfel extraction, normals, the digital structure, voxel file readers.
unfold_add_test(digital_surface_test SOURCES digital_surface_test.cc LIBS unfold_solver)
