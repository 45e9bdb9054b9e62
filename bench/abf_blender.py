# blender -b --factory-startup --python bench/abf_blender.py -- IN.obj OUT.obj
# Blender's UV > Unwrap, angle based (ABF++, Sheffer et al. 2005), on every face of a disc OBJ,
# no margin, holes not filled, no aspect correction, as bench/layout_vs_bff.sh runs it beside
# Unfold. Prints "uv_step_s <seconds>": the unwrap operator alone (import and export excluded).
import sys
import time

import bpy

src, dst = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.wm.read_factory_settings(use_empty=True)
if hasattr(bpy.ops.wm, "obj_import"):
    bpy.ops.wm.obj_import(filepath=src)
else:
    bpy.ops.import_scene.obj(filepath=src, split_mode="OFF")
obj = bpy.context.selected_objects[0]
bpy.context.view_layer.objects.active = obj
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="SELECT")
t0 = time.perf_counter()
bpy.ops.uv.unwrap(method="ANGLE_BASED", fill_holes=False, correct_aspect=False, margin=0.0)
t1 = time.perf_counter()
bpy.ops.object.mode_set(mode="OBJECT")
print(f"uv_step_s {t1 - t0:.6f}")
if hasattr(bpy.ops.wm, "obj_export"):
    bpy.ops.wm.obj_export(filepath=dst, export_selected_objects=True, export_uv=True, export_normals=False,
                          export_materials=False, forward_axis="Y", up_axis="Z")
else:
    bpy.ops.export_scene.obj(filepath=dst, use_selection=True, use_uvs=True, use_normals=False, use_materials=False)
