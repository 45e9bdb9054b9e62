# The UV layout picture (unfold_uvimage): exact pixels, flips, charts, clipping, heat maps, the
# OBJ reader, determinism.
unfold_add_test(uv_image_test SOURCES uv_image_test.cc LIBS unfold_uvimage)
