"""furbake for Blender: import baked shell fur and render it with the technique.

Install the zip that `engines/blender/build_zip.py` writes (Edit > Preferences > Get Extensions >
Install from Disk), or put this folder on `sys.path` and call `register()` (headless `bpy`).
File > Import > furbake fur (.glb/.gltf), or `bpy.ops.import_scene.furbake(filepath=...)`.
"""

bl_info = {
    "name": "furbake fur importer",
    "author": "furbake",
    "version": (0, 1, 0),
    "blender": (5, 0, 0),
    "location": "File > Import > furbake fur (.glb/.gltf)",
    "description": "Imports furbake shell fur with its material, motion and render settings",
    "category": "Import-Export",
}

if "bpy" in locals():
    import importlib

    for _m in (technique, format_names, format, import_fix, nodes, material, motion, joint_lag, render, preview, importer, ui):  # noqa: F821
        importlib.reload(_m)

import bpy

from . import technique, format_names, format, import_fix, nodes, material, motion, joint_lag, render, preview, importer, ui  # noqa: E402

CLASSES = (
    importer.IMPORT_SCENE_OT_furbake,
    importer.OBJECT_OT_furbake_bake_motion,
    render.SCENE_OT_furbake_render_settings,
    preview.SCENE_OT_furbake_preview_rig,
    ui.OBJECT_PT_furbake,
    ui.RENDER_PT_furbake,
)


def _menu_import(self, context):
    self.layout.operator(importer.IMPORT_SCENE_OT_furbake.bl_idname, text="furbake fur (.glb/.gltf)")


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_import.append(_menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu_import)
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
