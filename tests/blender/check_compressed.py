"""A `furbake bake --compress` file (EXT_meshopt_compression, required) is refused by the
add-on's operator before Blender's importer runs, with a message that says to bake without
--compress; Blender's own importer is tried on it too (it cannot decode the extension: if a
later Blender can, the Rust test says so), and the same input baked without --compress
imports with its fur through the operator (the control: the refusal is the extension's).
Reports one FURBAKE_RESULT line.

usage: check_compressed.py COMPRESSED.glb PLAIN.glb
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import bpy  # noqa: E402

import scene  # noqa: E402


def main(compressed, plain):
    scene.fresh()
    refused = None
    try:
        result = bpy.ops.import_scene.furbake(filepath=compressed)
        refused = None if result != {"CANCELLED"} else "cancelled without an error report"
    except RuntimeError as e:  # an ERROR report raises here
        refused = str(e)
    objects_after_refusal = len(bpy.data.objects)

    scene.fresh()
    stock_error = None
    try:
        bpy.ops.import_scene.gltf(filepath=compressed)
    except RuntimeError as e:
        stock_error = str(e)
    stock_objects = len(bpy.data.objects)

    scene.fresh()
    furs = scene.import_fur(plain)
    scene.report(refused=refused, objects_after_refusal=objects_after_refusal,
                 stock_error=stock_error, stock_objects=stock_objects, plain_fur_objects=len(furs))


main(sys.argv[1], sys.argv[2])
