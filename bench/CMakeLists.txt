# Benchmarks against CGAL (only with -DUNFOLD_BUILD_BENCH=ON). CGAL is header-only here and
# heavy to compile: build this target with -j1 on small machines.
find_package(CGAL 5.5 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)  # sets EIGEN3_FOUND / EIGEN3_INCLUDE_DIR for CGAL
include(CGAL_Eigen3_support)
if(NOT TARGET CGAL::Eigen3_support)
  message(FATAL_ERROR "CGAL::Eigen3_support not available (CGAL's parameterizers need Eigen)")
endif()

# cgal_parameterize MESH --method lscm|arap [--reps N]: CGAL's LSCM / ARAP, timed, with
# unfold::compute_metrics on the result, as one JSON line.
add_executable(cgal_parameterize cgal_parameterize.cc)
target_link_libraries(cgal_parameterize PRIVATE unfold_solver unfold_platform CGAL::CGAL CGAL::Eigen3_support)

# unfold_parameterize MESH [--preset NAME] [--reps N]: unfold::parameterize called N times in one
# process (as cgal_parameterize calls CGAL), the best call's stats JSON as one line.
add_executable(unfold_parameterize unfold_parameterize.cc)
target_link_libraries(unfold_parameterize PRIVATE unfold_json unfold_io unfold_solver unfold_platform unfold_warnings)

# layout_measure FILE.obj: the metrics of an OBJ's UV layout, read by its own small parser, as one
# JSON line (bench/layout_vs_bff.sh measures every tool's output with it).
add_executable(layout_measure layout_measure.cc)
target_link_libraries(layout_measure PRIVATE unfold_solver unfold_warnings)
