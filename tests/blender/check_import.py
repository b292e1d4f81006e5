"""Imports baked files with Blender's stock glTF importer and with the add-on's operator, under
this process's PYTHONHASHSEED, and checks what a user gets.

usage: check_import.py BAKED[=INPUT] ...
       check_import.py --add-custom-attribute BAKED.glb OUT.glb

For each BAKED file: whether Blender's own importer finished (`stock`), and through the
operator: every fur object has `_FUR` (FORMAT.md v3), its fur vertices' layers lie on k / N up
to 1 and their directions are unit vectors (the arrays line up), every fur material was rebuilt
(EEVEE: blended, back faces culled, transparent shadows) with the colour of the skin material its
extras name (its texture at TEXCOORD_3 times its factor), or --fur-colour's.
With INPUT (the file that was baked: .glb, .gltf or .obj), every input mesh and material is
there: each input object has the same faces per material (the fur's material slots aside) as
Blender's import of the input itself. Reports one FURBAKE_RESULT line; exit code 1 when an
operator import fails a check.

`--add-custom-attribute` writes a copy of a baked GLB whose skin primitives carry one more
`_`-prefixed attribute (the skin's TEXCOORD_0 accessor again, as `_SKIN_EXTRA`): two custom
attributes in one mesh, where Blender 5.0's importer misaligns them on some hash seeds; the
operator's work-around (import_fix.py) must import it on every seed.
"""

import collections
import json
import os
import struct
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def gltf_json(path):
    from furbake_blender import format as fmt
    return fmt.gltf_document(path)


def add_custom_attribute(src, dst):
    data = open(src, "rb").read()
    length = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + length])
    rest = data[20 + length:]
    for mesh in doc["meshes"]:
        for prim in mesh["primitives"]:
            # A VEC2, unlike _FUR's VEC3: paired with the wrong name, the shapes clash and the
            # stock import aborts (a VEC3 would land in the wrong attribute without a word).
            if "_FUR" not in prim["attributes"] and "TEXCOORD_0" in prim["attributes"]:
                prim["attributes"]["_SKIN_EXTRA"] = prim["attributes"]["TEXCOORD_0"]
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + rest
    with open(dst, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body)


if len(sys.argv) == 4 and sys.argv[1] == "--add-custom-attribute":
    add_custom_attribute(sys.argv[2], sys.argv[3])
    sys.exit(0)

import scene  # noqa: E402
from scene import bpy, motion, np  # noqa: E402
from furbake_blender import format as fmt  # noqa: E402


def faces_per_material(obj, skip_fur=True):
    """{material name (without Blender's .001 suffix): face count} of a mesh object."""
    mesh = obj.data
    index = np.empty(len(mesh.polygons), dtype=np.int64)
    mesh.polygons.foreach_get("material_index", index)
    out = collections.Counter()
    for slot, count in zip(*np.unique(index, return_counts=True)):
        m = obj.material_slots[slot].material if slot < len(obj.material_slots) else None
        if skip_fur and m is not None and fmt.fur_extras(m) is not None:
            continue
        out[fmt.base_name(m.name) if m is not None else ""] += int(count)
    return dict(out)


def input_contents(path):
    """What Blender's import of the input holds: {object name: faces per material} (an OBJ: its
    one mesh's triangle count), and the input's material names."""
    scene.fresh()
    if path.lower().endswith(".obj"):
        bpy.ops.wm.obj_import(filepath=path)
        tris = sum(len(p.vertices) - 2 for o in bpy.context.scene.objects if o.type == "MESH"
                   for p in o.data.polygons)
        return {"obj_triangles": tris}, []
    assert bpy.ops.import_scene.gltf(filepath=path) == {"FINISHED"}, path
    objects = {o.name: faces_per_material(o, skip_fur=False)
               for o in bpy.context.scene.objects if o.type == "MESH"}
    names = sorted(fmt.material_names(gltf_json(path)).values())
    return objects, names


def fur_vertices(obj):
    """Indices of the vertices of the object's fur faces."""
    mesh = obj.data
    fur_slots = [i for i, s in enumerate(obj.material_slots) if s.material is not None
                 and s.material.get("furbake_material")]
    index = np.empty(len(mesh.polygons), dtype=np.int64)
    mesh.polygons.foreach_get("material_index", index)
    corner_vert = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", corner_vert)
    loop_start = np.empty(len(mesh.polygons), dtype=np.int64)
    mesh.polygons.foreach_get("loop_start", loop_start)
    fur_faces = np.isin(index, fur_slots)
    corners = (loop_start[fur_faces][:, None] + np.arange(3)[None, :]).ravel()
    return np.unique(corner_vert[corners])


def colour_problem(fur_material, extras, skin):
    """What is wrong with a rebuilt fur material's colour (None: nothing): --fur-colour's
    shader_defaults.base_colour; else the skin's base colour texture at TEXCOORD_3 (UVMap.003)
    times its factor, or its factor."""
    group = next(n for n in fur_material.node_tree.nodes if n.bl_idname == "ShaderNodeGroup")
    socket = group.inputs["Base Colour"]
    if extras.get("fur_colour_override") or skin is None:
        want = tuple(extras["shader_defaults"]["base_colour"])
    else:
        texture, want = scene.fur_material.base_colour_texture(skin)
        if texture is not None:
            if not socket.is_linked:
                return "the skin has a texture, the fur a constant colour"
            images = [n for n in scene.upstream(socket.links[0].from_node) if n.bl_idname == "ShaderNodeTexImage"]
            uvs = [n.uv_map for n in scene.upstream(socket.links[0].from_node) if n.bl_idname == "ShaderNodeUVMap"]
            if [n.image for n in images] != [texture.image] or uvs != [fmt.UV_SKIN_COLOUR]:
                return "base colour from %s at %s, the skin's is %s at %s" % (
                    [n.image.name for n in images], uvs, texture.image.name, fmt.UV_SKIN_COLOUR)
            # TEXCOORD_3 holds the skin's UV with its KHR_texture_transform applied: a
            # transform between it and the texture would apply it twice.
            mappings = [n for n in scene.upstream(socket.links[0].from_node) if n.bl_idname == "ShaderNodeMapping"]
            if mappings:
                return "the skin texture's transform applied again to TEXCOORD_3, which has it"
            return None
    if socket.is_linked:
        return "a texture where the colour is constant %s" % (want,)
    if not np.allclose(tuple(socket.default_value)[:3], want[:3], atol=1e-5):
        return "base colour %s, expected %s" % (tuple(socket.default_value)[:3], tuple(want)[:3])
    return None


def check(baked, source):
    entry, problems = {}, []
    expected, input_materials = input_contents(source) if source else (None, [])
    scene.fresh()
    try:
        entry["stock"] = bpy.ops.import_scene.gltf(filepath=baked) == {"FINISHED"}
    except RuntimeError as e:
        entry["stock"], entry["stock_error"] = False, str(e).strip().splitlines()[-1][-200:]
    scene.fresh()
    furs = scene.import_fur(baked)
    entry["furbake"] = True
    entry["fur_objects"] = len(furs)
    doc = gltf_json(baked)
    baked_names = fmt.material_names(doc)
    layers, lengths = [], []
    for obj in furs:
        mesh = obj.data
        if fmt.FUR not in mesh.attributes:
            problems.append("%s: no %s attribute" % (obj.name, fmt.FUR))
            continue
        on = fur_vertices(obj)
        direction = scene.fur_directions(mesh)[on]
        layer = scene.layer_values(mesh)[on]
        shells = obj["furbake_shells"]
        layers.append(layer)
        lengths.append(np.linalg.norm(direction, axis=1))
        on_grid = float(np.abs(layer * shells - np.round(layer * shells)).max())
        # Shells are k = 1..N; fins (--fins) stand on the skin, layer 0 at their roots. A
        # quantised layer is the nearest 16-bit step to k / N.
        records = (fmt.fur_extras(mesh) or {}).get("primitives") or []
        lowest = 0.0 if any(isinstance(p, dict) and p.get("fins") for p in records) else 1.0 / shells
        if on_grid > 1e-3 or abs(layer.max() - 1.0) > 1e-6 or abs(layer.min() - lowest) > 1e-5:
            problems.append("%s: layers off k / N (off grid %g, range %g..%g)" % (
                obj.name, on_grid, layer.min(), layer.max()))
        # Lag per joint on exactly the objects an armature deforms (the others: the object's).
        skinned = any(m.type == "ARMATURE" and m.object is not None for m in obj.modifiers)
        has_joint_lag = motion.JOINT_MODIFIER_NAME in obj.modifiers
        entry.setdefault("joint_lag", []).append(has_joint_lag)
        if skinned != has_joint_lag:
            problems.append("%s: skinned %s but joint-lag modifier %s" % (obj.name, skinned, has_joint_lag))
        for slot in obj.material_slots:
            m = slot.material
            extras = fmt.fur_extras(m)
            if extras is None:
                continue
            if not m.get("furbake_material"):
                problems.append("%s: fur material %s not rebuilt" % (obj.name, m.name))
                continue
            eevee = (m.surface_render_method, m.use_backface_culling, m.use_transparent_shadow)
            if eevee != ("BLENDED", True, True):
                problems.append("%s: EEVEE settings %s" % (m.name, eevee))
            want = baked_names.get(extras.get("skin_material"))
            got = fmt.base_name(m.get("furbake_skin", "")) or None
            if not extras.get("fur_colour_override") and want != got:
                problems.append("%s takes its colour from %r, its extras name %r" % (m.name, got, want))
            colour = colour_problem(m, extras, bpy.data.materials.get(m.get("furbake_skin", "")))
            if colour:
                problems.append("%s: %s" % (m.name, colour))
    if layers:
        layer, length = np.concatenate(layers), np.concatenate(lengths)
        entry.update(layer_min=float(layer.min()), layer_max=float(layer.max()),
                     direction_length_min=float(length.min()), direction_length_max=float(length.max()))
        if abs(length.min() - 1.0) > 1e-3 or abs(length.max() - 1.0) > 1e-3:
            problems.append("fur directions not unit: %g..%g" % (length.min(), length.max()))
    # Every input mesh and material is there, with all its faces.
    if expected is not None:
        objects = {o.name: o for o in bpy.context.scene.objects if o.type == "MESH"}
        if "obj_triangles" in expected:
            skin_faces = sum(sum(faces_per_material(o).values()) for o in objects.values())
            entry["input_triangles"], entry["skin_faces"] = expected["obj_triangles"], skin_faces
            if skin_faces != expected["obj_triangles"]:
                problems.append("skin has %d faces, the OBJ %d triangles" % (skin_faces, expected["obj_triangles"]))
        else:
            entry["input_objects"] = len(expected)
            for name, want in expected.items():
                got = faces_per_material(objects[name]) if name in objects else None
                if got != want:
                    problems.append("input object %s: faces per material %s, in the input %s" % (name, got, want))
            present = {fmt.base_name(m.name) for m in bpy.data.materials}
            missing = [n for n in input_materials if n not in present]
            entry["input_materials"] = len(input_materials)
            if missing:
                problems.append("input materials missing: %s" % missing)
    entry["problems"] = problems
    return entry, not problems


results = {}
failed = False
for arg in sys.argv[1:]:
    baked, _, source = arg.partition("=")
    try:
        entry, ok = check(baked, source or None)
    except Exception as e:  # noqa: BLE001 (reported, then the exit code fails the test)
        entry, ok = {"furbake": False, "error": str(e)[-300:]}, False
    failed = failed or not ok
    results[os.path.basename(baked)] = entry
scene.report(seed=os.environ.get("PYTHONHASHSEED"), files=results)
sys.exit(1 if failed else 0)
