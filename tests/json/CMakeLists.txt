unfold_add_test(json_test SOURCES options_json_test.cc LIBS unfold_json)
