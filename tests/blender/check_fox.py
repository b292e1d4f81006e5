"""The shared Fox (baked by the test) through the add-on: its colours, its Walk with the fur on.

usage: check_fox.py FOX_FUR_GLB OUT_DIR [VIEWER_PNG]. VIEWER_PNG: our viewer's screenshot of the
rest pose (`furbake view --screenshot --size 200x200 --camera 30,15 --animation none`), for the
look. Renders stay outside the repository."""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene  # noqa: E402
from scene import bpy, np  # noqa: E402

glb, out = sys.argv[1], sys.argv[2]
viewer_png = sys.argv[3] if len(sys.argv) > 3 else None
SIZE, SAMPLES = 200, 8
facts = {}
started = time.time()

scene.fresh()
obj = scene.import_fur(glb)[0]
scene.viewer_camera_and_light([obj])
scene.cycles(SIZE, SAMPLES)
sc = bpy.context.scene

# The fur takes the model's colours: its base colour is the skin's own texture, at the skin's UVs.
inputs = scene.technique_inputs(obj)
link = inputs["Base Colour"].links[0]
texture = next(n for n in scene.upstream(link.from_node) if n.bl_idname == "ShaderNodeTexImage")
skin = next(s.material for s in obj.material_slots if not s.material.get("furbake_material"))
skin_images = {n.image.name for n in skin.node_tree.nodes if n.bl_idname == "ShaderNodeTexImage"}
facts["fur_colour_image"] = texture.image.name
assert texture.image.name in skin_images, (texture.image.name, skin_images)
uv = texture.inputs["Vector"].links[0].from_node
# Version 2: at TEXCOORD_3 (UVMap.003), the skin's own UVs carried on each fur vertex.
assert uv.bl_idname == "ShaderNodeUVMap" and uv.uv_map == "UVMap.003", uv.uv_map
assert skin.get("furbake_skin_shaded"), skin.name  # the skin is layer 0: root-shadowed

# The Walk plays: the armature deforms skin and fur; the motion modifier comes after it.
kinds = [m.type for m in obj.modifiers]
facts["modifiers"] = kinds
assert kinds.index("NODES") > kinds.index("ARMATURE"), kinds
# The Walk from its start, its fur's lag per joint keyed again for it.
walk = bpy.data.actions["Walk"]
arm = scene.play(obj, walk)
f0, f1 = 0, int(walk.frame_range[1] / 2)
fur_material = next(s.material for s in obj.material_slots if s.material.get("furbake_material"))
length = float(fur_material["furbake"]["length"])  # scene units, as the world positions
record = obj.data["furbake"]["primitives"][0]
base, fur_count = int(record["base_vertex_count"]), int(record["vertex_count"])
shells = int(fur_material["furbake"]["shells"])
# Version 2's layout: the skin's own vertices, then the fur's shells k = 1..N, V apiece.
_, layer = scene.evaluated_points(obj)
fur = np.nonzero(layer > 0.0)[0]
skin_vertices = np.nonzero(layer == 0.0)[0]
facts["fur_vertices"], facts["skin_vertices"] = int(len(fur)), int(len(skin_vertices))
assert len(fur) == fur_count == shells * base, (len(fur), fur_count, shells, base)
assert np.allclose(layer[fur], np.repeat(np.arange(1, shells + 1) / shells, base)), "shell order"
first, tips = fur[:base], fur[-base:]


def strand_lengths():
    p, _ = scene.evaluated_points(obj)
    return p, np.linalg.norm(p[tips] - p[first], axis=1)


sc.frame_set(f0)
p0, d0 = strand_lengths()
sc.frame_set(f1)
p1, d1 = strand_lengths()
moved = np.linalg.norm(p1[skin_vertices] - p0[skin_vertices], axis=1).max()
size = float(np.linalg.norm(p0.max(axis=0) - p0.min(axis=0)))
facts["walk_root_motion_max_over_size"] = float(moved / size)
facts["tip_distance_mean_over_length"] = [float(d0.mean() / length), float(d1.mean() / length)]
assert moved > 0.01 * size, facts
# The fur stays on the skin while walking: every tip within its (bent) length of its first
# shell, and the mean distance unchanged by the walk.
assert d1.max() < 3.0 * length and abs(d1.mean() / d0.mean() - 1.0) < 0.1, facts

renders = {}
for frame in (f0, f1):
    sc.frame_set(frame)
    renders[frame] = scene.render(os.path.join(out, "fox_walk_%02d.png" % frame))
scene.hide_fur(obj)
sc.frame_set(f0)
skin_only = scene.render(os.path.join(out, "fox_skin_%02d.png" % f0))
fur = renders[f0]
only = scene.fur_only(fur, skin_only)
facts["coverage_fur_px"] = int(scene.coverage(fur).sum())
facts["coverage_skin_px"] = int(scene.coverage(skin_only).sum())
facts["fur_only_luminance"] = float(scene.luminance(fur[only][:, :3]).mean())
assert facts["coverage_fur_px"] > 1.02 * facts["coverage_skin_px"], facts
assert facts["fur_only_luminance"] > 0.05, facts
changed = np.abs(renders[f1][..., :3] - renders[f0][..., :3]).max(axis=2) > 0.1
facts["walk_changed_px"] = int(changed.sum())
assert changed.sum() > 100, facts
# The fur's rendered colour is the skin's: same chromaticity, not the bake's default orange.
def chroma(rgb):
    m = rgb.mean(axis=0)
    return m / m.sum()
fur_chroma = chroma(fur[only][:, :3])
skin_chroma = chroma(skin_only[scene.coverage(skin_only)][:, :3])
facts["chroma_fur_only"] = [float(c) for c in fur_chroma]
facts["chroma_skin"] = [float(c) for c in skin_chroma]
assert np.abs(fur_chroma - skin_chroma).max() < 0.08, facts

# Against our viewer, in the rest pose, under the add-on's preview rig: the same look
# (scene.look_matches). The control, the layer occlusion on the albedo (the old darkening),
# must fail it.
if viewer_png:
    scene.fresh()
    obj = scene.import_fur(glb)[0]
    for armature in bpy.data.armatures:
        armature.pose_position = "REST"
    scene.viewer_camera_and_light([obj])
    scene.cycles(SIZE, SAMPLES, transparent=False)
    viewer = scene.load_rgba(viewer_png)
    look = scene.look_against(scene.render(os.path.join(out, "fox_rest.png")), viewer)
    facts["viewer_look"] = look
    assert look["iou"] > 0.85, look
    assert scene.look_matches(look), look
    scene.set_occlusion(obj, 1.0)
    darkened = scene.look_against(scene.render(os.path.join(out, "fox_rest_occluded.png")), viewer)
    facts["viewer_look_control_occluded"] = darkened
    assert not scene.look_matches(darkened), darkened
facts["seconds"] = time.time() - started
scene.report(**facts)
