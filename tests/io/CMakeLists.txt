unfold_add_test(io_test SOURCES io_test.cc LIBS unfold_io)
