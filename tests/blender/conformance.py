"""Evaluates the Blender add-on's maths on given inputs, for crates/furbake-technique/tests/
conformance.rs, which compares the results with the technique's CPU reference.

    python3 tests/blender/conformance.py PLAN.json OUT.json     (the python3 with pip's bpy)

- spring: motion.py's Spring (what `bake_velocity` keyframes) from `initial`, stepped through
  `steps` ([tx, ty, tz, dt] each): [value xyz, rate xyz] after every step.
- motion: the "furbake motion" Geometry Nodes group (motion.py motion_group, gravity +
  movement + wind + growth + bound_offset) evaluated by Blender's depsgraph at scene frame
  `frame` of `fps` on one object per entry of `objects` (its modifier inputs: gravity, down,
  movement_scale, flip, velocity, fur_length, wind_direction, wind_strength, wind_gust_hz,
  wind_turbulence_scale, growth),
  each point a lone triangle whose vertex 0 is at `pos`, whose normal (the strand direction
  the group reads) is `dir`, and whose _LAYER is `l`: the displaced vertex 0 of every point.

- shader: the add-on's shader node groups (material.py: `technique_group`, which builds the
  "furbake fur" group and one group per technique function, material.FUNCTIONS), each
  evaluation {"name", "group" (a FUNCTIONS name, or "fur"), "output", "samples": [{input
  socket: number or [r, g, b]}, ..]} baked by Cycles: one quad per sample, each input a face
  attribute read by an Attribute node, the output into an Emission shader, baked (EMIT) into a
  float image, a texel per quad. Per evaluation [[r, g, b] per sample] (a float output in all
  three; a vector output's x, y, z).

Each of `variants` runs every part the plan has, with the add-on's module constants set as it
says (`set`: [[module, NAME, value], ..], e.g. a control with technique.SPRING_HZ changed), the
constants restored after, and with the shader groups edited after the add-on builds them
(`edit`: [{"group", "operation", "input", "value", "set_operation" | "set_value"}, ..]: every
Math node of that operation whose unlinked input `input` holds `value` gets the new operation
or value; none matching is an error). OUT: {"variants": {name: {"spring": [..], ..}}}.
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
from furbake_blender import material  # noqa: E402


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
            "Fur Length": o["fur_length"], "Wind Direction": tuple(o["wind_direction"]),
            "Wind Strength": o["wind_strength"], "Wind Gust Hz": o["wind_gust_hz"],
            "Wind Turbulence Scale": o["wind_turbulence_scale"], "Growth": o["growth"],
        }
        for name, value in values.items():
            mod[motion.socket_id(group, name)] = value
        made.append((obj, len(o["points"])))
    # The wind's clock: the scene's time, frame / fps seconds.
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = plan["fps"], 1.0
    scene.frame_set(plan["frame"])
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


def fur_group_samples(name):
    """The sub-slab count of an evaluation's `fur` or `fur@M` group."""
    return int(name.split("@")[1]) if name.startswith("fur@") else 1


def shader_groups(evaluations, edits, fur_samples=None):
    """The add-on's shader groups, built afresh by its own code, then edited. `fur_samples`
    (a control) builds every `fur@M` group with that many sub-slabs instead of M."""
    for g in list(bpy.data.node_groups):
        if g.bl_idname == "ShaderNodeTree" and g.name.startswith("furbake "):
            bpy.data.node_groups.remove(g)
    material.technique_group()
    # The functions the fur material calls outside the group (slab_drift).
    for name in material.FUNCTIONS:
        material.function_group(name)
    for m in sorted({fur_group_samples(e["group"]) for e in evaluations if e["group"].startswith("fur")}):
        if m > 1 and fur_samples is None:
            material.technique_group(m)
        elif m > 1:
            # A second group of fur_samples sub-slabs under the name of M's.
            keep = bpy.data.node_groups[material.technique_group_name(fur_samples)]
            keep.name = "furbake kept"
            material.technique_group(fur_samples).name = material.technique_group_name(m)
            keep.name = material.technique_group_name(fur_samples)
    for e in edits:
        group = bpy.data.node_groups[material.function_group_name(e["group"])]
        def matches(n):
            if n.bl_idname != "ShaderNodeMath" or n.operation != e["operation"]:
                return False
            if e.get("input") is None:
                return True
            socket = n.inputs[e["input"]]
            return not socket.is_linked and abs(socket.default_value - e["value"]) < 1e-6
        hits = [n for n in group.nodes if matches(n)]
        if not hits:
            raise KeyError("no node in %s matches %r" % (group.name, e))
        for n in hits:
            if "set_operation" in e:
                n.operation = e["set_operation"]
            if "set_value" in e:
                n.inputs[e["input"]].default_value = e["set_value"]


def bake(evaluation, missing_ok=False):
    """One evaluation's output on its samples (see the module's doc). `missing_ok`: inputs the
    group lacks are left out (a control's group of fewer sub-slabs has no "Noise j" for the
    later ones); otherwise they are an error."""
    samples = evaluation["samples"]
    count = len(samples)
    w = 16
    h = (count + w - 1) // w
    verts, faces, uvs = [], [], []
    for i in range(count):
        x, y = i % w, i // w
        base = len(verts)
        corners = [(x, y), (x + 1, y), (x + 1, y + 1), (x, y + 1)]
        verts += [(cx, cy, 0.0) for cx, cy in corners]
        faces.append(tuple(range(base, base + 4)))
        uvs += [(cx / w, cy / h) for cx, cy in corners]
    mesh = bpy.data.meshes.new("shader conformance")
    mesh.from_pydata(verts, [], faces)
    uv = mesh.uv_layers.new(name="UV")
    uv.data.foreach_set("uv", [c for loop in mesh.loops for c in uvs[loop.vertex_index]])
    obj = bpy.data.objects.new("shader conformance", mesh)
    bpy.context.scene.collection.objects.link(obj)

    mat = bpy.data.materials.new("shader conformance")
    mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    name = evaluation["group"]
    group = bpy.data.node_groups[material.technique_group_name(fur_group_samples(name))
                                 if name == "fur" or name.startswith("fur@")
                                 else material.function_group_name(name)]
    node = tree.nodes.new("ShaderNodeGroup")
    node.node_tree = group
    # Each input a face attribute: constant over its quad, not interpolated.
    for k, socket in enumerate(sorted(samples[0])):
        if missing_ok and socket not in node.inputs:
            continue
        vector = isinstance(samples[0][socket], list)
        attr = mesh.attributes.new("in%d" % k, "FLOAT_VECTOR" if vector else "FLOAT", "FACE")
        if vector:
            attr.data.foreach_set("vector", [c for s in samples for c in s[socket]])
        else:
            attr.data.foreach_set("value", [s[socket] for s in samples])
        read = tree.nodes.new("ShaderNodeAttribute")
        read.attribute_type = "GEOMETRY"
        read.attribute_name = attr.name
        tree.links.new(read.outputs["Vector" if vector else "Fac"], node.inputs[socket])
    emission = tree.nodes.new("ShaderNodeEmission")
    emission.inputs["Strength"].default_value = 1.0
    tree.links.new(node.outputs[evaluation["output"]], emission.inputs["Color"])
    out = tree.nodes.new("ShaderNodeOutputMaterial")
    tree.links.new(emission.outputs[0], out.inputs["Surface"])
    image = bpy.data.images.new("shader conformance", w, h, float_buffer=True, alpha=True)
    image.colorspace_settings.name = "Non-Color"
    texture = tree.nodes.new("ShaderNodeTexImage")
    texture.image = image
    tree.nodes.active = texture
    mesh.materials.append(mat)

    for o in bpy.context.scene.objects:
        o.select_set(o == obj)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.object.bake(type="EMIT", margin=0, use_clear=True)
    pixels = list(image.pixels)
    result = [pixels[4 * i:4 * i + 3] for i in range(count)]
    bpy.data.objects.remove(obj)
    bpy.data.meshes.remove(mesh)
    bpy.data.materials.remove(mat)
    bpy.data.images.remove(image)
    return result


def run_shader(plan, edits, fur_samples=None):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    # Each quad's value is constant: one sample per texel is exact.
    scene.cycles.samples = 1
    shader_groups(plan["evaluations"], edits, fur_samples)
    return {e["name"]: bake(e, missing_ok=fur_samples is not None) for e in plan["evaluations"]}


PARTS = {
    "spring": lambda plan, v: run_spring(plan),
    "motion": lambda plan, v: run_motion(plan),
    "shader": lambda plan, v: run_shader(plan, v.get("edit", []), v.get("fur_samples")),
}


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
            result[v["name"]] = {part: run(plan[part], v) for part, run in PARTS.items() if part in plan}
        finally:
            for m, name, value in reversed(saved):
                setattr(m, name, value)
    with open(out_file, "w") as f:
        json.dump({"variants": result}, f)


main()
