"""Imports a bake of the generated placements scene (furbake_core::demo::placements_scene: one
mesh shown by two nodes, the second mirrored, and one mesh on a node with
EXT_mesh_gpu_instancing) through the add-on's operator, and reports every object that shows
fur: where its fur stands (the world centre of its bounds, in glTF's Y-up axes), whether its
fur material was rebuilt and whether it has the motion modifier. Blender's importer makes one
object per node and per instance, sharing the mesh. Reports one FURBAKE_RESULT line.

usage: check_placements.py BAKED.glb
"""

import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import scene  # noqa: E402
from mathutils import Vector  # noqa: E402
from furbake_blender import format as fmt  # noqa: E402
from furbake_blender import motion  # noqa: E402


def main(baked):
    scene.fresh()
    furs = scene.import_fur(baked)
    objects = []
    for obj in furs:
        corners = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
        centre = sum(corners, Vector((0.0, 0.0, 0.0))) / len(corners)
        materials = [s.material for s in obj.material_slots if fmt.fur_extras(s.material) is not None]
        objects.append({
            "name": obj.name,
            "mesh": obj.data.name,
            # Blender's Z-up back to glTF's Y-up: (x, y, z) -> (x, z, -y).
            "centre": [centre.x, centre.z, -centre.y],
            "mirrored": obj.matrix_world.determinant() < 0.0,
            "fur_rebuilt": bool(materials) and all(m.get("furbake_material") for m in materials),
            "motion": obj.modifiers.get(motion.MODIFIER_NAME) is not None,
        })
    print("FURBAKE_RESULT " + json.dumps({"objects": objects}))


main(sys.argv[1])
