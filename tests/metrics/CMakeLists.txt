# Eigen is only used by the test's independent reference (SVD, least squares).
unfold_add_test(metrics_test SOURCES metrics_test.cc LIBS unfold_solver Eigen3::Eigen)
