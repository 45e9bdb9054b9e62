# Eigen is only used by the test's independent reference (SVD, least squares).
unfold_add_test(metrics_test SOURCES metrics_test.cc LIBS unfold_solver Eigen3::Eigen)
# (The exact orientation predicate is internal: solver/src.)
unfold_add_test(layout_defects_test SOURCES layout_defects_test.cc LIBS unfold_solver)
target_include_directories(layout_defects_test PRIVATE ${CMAKE_SOURCE_DIR}/solver/src)
