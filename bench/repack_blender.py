# blender -b --factory-startup --python bench/repack_blender.py -- IN.obj OUT.obj MARGIN
# Imports the OBJ with its UVs, runs UV > Pack Islands (rotation allowed, the given margin) on all
# faces, writes the OBJ with the packed UVs (bench/repack_vs_blender.sh).
import sys

import bpy

src, dst, margin = sys.argv[sys.argv.index("--") + 1:][:3]
bpy.ops.wm.read_factory_settings(use_empty=True)
if hasattr(bpy.ops.wm, "obj_import"):
    bpy.ops.wm.obj_import(filepath=src)
else:
    bpy.ops.import_scene.obj(filepath=src, split_mode="OFF")
obj = bpy.context.selected_objects[0]
bpy.context.view_layer.objects.active = obj
bpy.ops.object.mode_set(mode="EDIT")
bpy.ops.mesh.select_all(action="SELECT")
bpy.ops.uv.select_all(action="SELECT")
bpy.ops.uv.pack_islands(rotate=True, margin=float(margin))
bpy.ops.object.mode_set(mode="OBJECT")
if hasattr(bpy.ops.wm, "obj_export"):
    bpy.ops.wm.obj_export(filepath=dst, export_selected_objects=True, export_uv=True, export_normals=False,
                          export_materials=False, forward_axis="Y", up_axis="Z")
else:
    bpy.ops.export_scene.obj(filepath=dst, use_selection=True, use_uvs=True, use_normals=False, use_materials=False)
