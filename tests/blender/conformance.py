"""Evaluates the Blender add-on's maths on given inputs, for crates/furbake-technique/tests/
conformance.rs, which compares the results with the technique's CPU reference.

    python3 tests/blender/conformance.py PLAN.json OUT.json     (the python3 with pip's bpy)

- spring: motion.py's Spring (what `bake_velocity` keyframes) from `initial`, stepped through
  `steps` ([tx, ty, tz, dt] each): [value xyz, rate xyz] after every step.
- motion: the "furbake motion" Geometry Nodes group (motion.py motion_group, gravity +
  movement + bound_offset) evaluated by Blender's depsgraph on one object per entry of
  `objects` (its modifier inputs: gravity, down, movement_scale, flip, velocity, fur_length),
  each point a lone triangle whose vertex 0 is at `pos`, whose normal (the strand direction
  the group reads) is `dir`, and whose _LAYER is `l`: the displaced vertex 0 of every point.

Each of `variants` runs both with the add-on's module constants set as it says
(`set`: [[module, NAME, value], ..], e.g. a control with technique.SPRING_HZ changed), the
constants restored after. OUT: {"variants": {name: {"spring": [..], "motion": [..]}}}.
"""

import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "engines", "blender"))

import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

import furbake_blender  # noqa: E402,F401
from furbake_blender import format as fmt  # noqa: E402
from furbake_blender import technique  # noqa: E402
from furbake_blender import motion  # noqa: E402


def run_spring(plan):
    s = motion.Spring(plan["initial"])
    out = []
    for x, y, z, dt in plan["steps"]:
        s.step(Vector((x, y, z)), dt)
        out.append(list(s.value) + list(s.rate))
    return out


def perpendicular(d):
    a = Vector((1.0, 0.0, 0.0)) if abs(d.x) < 0.9 else Vector((0.0, 1.0, 0.0))
    u = d.cross(a).normalized()
    return u, d.cross(u)


def run_motion(plan):
    group = bpy.data.node_groups.get(motion.GROUP_NAME)
    if group is not None:
        bpy.data.node_groups.remove(group)
    group = motion.motion_group()
    made = []
    for k, o in enumerate(plan["objects"]):
        verts, faces, layers = [], [], []
        for p in o["points"]:
            pos, d = Vector(p["pos"]), Vector(p["dir"]).normalized()
            u, w = perpendicular(d)
            # Counter-clockwise about d: u x (d x u) = d, so the face (and vertex) normal is d.
            base = len(verts)
            verts += [pos, pos + u * 0.01, pos + w * 0.01]
            faces.append((base, base + 1, base + 2))
            layers += [p["l"]] * 3
        mesh = bpy.data.meshes.new("conformance %d" % k)
        mesh.from_pydata([tuple(v) for v in verts], [], faces)
        attr = mesh.attributes.new(fmt.LAYER, "FLOAT", "POINT")
        attr.data.foreach_set("value", layers)
        obj = bpy.data.objects.new("conformance %d" % k, mesh)
        bpy.context.scene.collection.objects.link(obj)
        mod = obj.modifiers.new(motion.MODIFIER_NAME, "NODES")
        mod.node_group = group
        values = {
            "Gravity": o["gravity"], "Down": tuple(o["down"]), "Movement Scale": o["movement_scale"],
            "Movement Flip": tuple(o["flip"]), "Velocity": tuple(o["velocity"]),
            "Fur Length": o["fur_length"],
        }
        for name, value in values.items():
            mod[motion.socket_id(group, name)] = value
        made.append((obj, len(o["points"])))
    depsgraph = bpy.context.evaluated_depsgraph_get()
    out = []
    for obj, count in made:
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        if len(mesh.vertices) != 3 * count:
            raise RuntimeError("the motion group changed the vertex count")
        out += [list(mesh.vertices[3 * i].co) for i in range(count)]
        evaluated.to_mesh_clear()
    for obj, _ in made:
        mesh = obj.data
        bpy.data.objects.remove(obj)
        bpy.data.meshes.remove(mesh)
    return out


def main():
    plan_file, out_file = sys.argv[1:3]
    with open(plan_file) as f:
        plan = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    modules = {"technique": technique, "motion": motion}
    result = {}
    for v in plan["variants"]:
        saved = []
        for module, name, value in v.get("set", []):
            m = modules[module]
            if not hasattr(m, name):
                raise KeyError("%s has no %s" % (module, name))
            saved.append((m, name, getattr(m, name)))
            setattr(m, name, value)
        try:
            result[v["name"]] = {"spring": run_spring(plan["spring"]), "motion": run_motion(plan["motion"])}
        finally:
            for m, name, value in reversed(saved):
                setattr(m, name, value)
    with open(out_file, "w") as f:
        json.dump({"variants": result}, f)


main()
