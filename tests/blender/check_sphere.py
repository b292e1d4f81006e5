"""The demo sphere through the add-on: Cycles renders, gravity, lag, render settings, colour.

usage: check_sphere.py STRANDS_GLB CLASSIC_GLB OUT_DIR. Asserts; the Rust test reads the
FURBAKE_RESULT line and the exit code."""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene  # noqa: E402
from scene import bpy, motion, np  # noqa: E402

strands_glb, classic_glb, out = sys.argv[1], sys.argv[2], sys.argv[3]
# Optional: our viewer's screenshot of STRANDS_GLB at the same size and camera
# (`furbake view --screenshot --size 200x200 --camera 30,15`).
viewer_png = sys.argv[4] if len(sys.argv) > 4 else None
SIZE, SAMPLES = 200, 8
facts = {}
started = time.time()


def setup(path, **options):
    scene.fresh()
    furs = scene.import_fur(path, **options)
    scene.viewer_camera_and_light(furs)
    scene.cycles(SIZE, SAMPLES)
    return furs[0]


def png(name):
    return os.path.join(out, name)


# 1. Default import: the fur shows, not black, beyond the skin's silhouette, in its colour.
obj = setup(strands_glb)
assert bpy.context.scene.cycles.transparent_max_bounces >= 2 * obj["furbake_shells"], \
    bpy.context.scene.cycles.transparent_max_bounces
fur = scene.render(png("sphere_fur.png"))
scene.hide_fur(obj)
skin = scene.render(png("sphere_skin.png"))
scene.hide_fur(obj, hidden=False)
only = scene.fur_only(fur, skin)
facts["coverage_fur_px"] = int(scene.coverage(fur).sum())
facts["coverage_skin_px"] = int(scene.coverage(skin).sum())
facts["fur_only_px"] = int(only.sum())
lum_fur_only = float(scene.luminance(fur[only][:, :3]).mean())
covered = scene.coverage(fur)
mean_rgb = fur[covered][:, :3].mean(axis=0)
facts["fur_only_luminance"] = lum_fur_only
facts["mean_rgb"] = [float(c) for c in mean_rgb]
assert facts["coverage_fur_px"] > 1.02 * facts["coverage_skin_px"], facts
assert only.sum() > 100, facts
assert lum_fur_only > 0.05, facts
# The material takes the model's colour: the skin's base colour factor (orange, 0.8/0.5/0.3).
inputs = scene.technique_inputs(obj)
base = tuple(inputs["Base Colour"].default_value[:3])
skin_material = next(s.material for s in obj.material_slots if not s.material.get("furbake_material"))
facts["fur_base_colour"] = [round(c, 4) for c in base]
assert np.allclose(base, (0.8, 0.5, 0.3), atol=1e-4), base
assert mean_rgb[0] > mean_rgb[1] > mean_rgb[2], mean_rgb

# 1b. Against our viewer at the same camera, under its light rig (the add-on's preview rig:
# sun, sky, tone curve): the same silhouette (fur included) and the same look (luminance,
# colour, hue; scene.look_matches). The control, the technique's layer occlusion on the
# albedo (the add-on's old darkening: 0.67x the viewer's luminance), must fail the look.
if viewer_png:
    viewer = scene.load_rgba(viewer_png)
    bpy.context.scene.render.film_transparent = False
    look = scene.look_against(scene.render(png("sphere_fur_opaque.png")), viewer)
    facts["viewer_look"] = look
    assert look["iou"] > 0.9, facts
    assert scene.look_matches(look), look
    scene.set_occlusion(obj, 1.0)
    darkened = scene.look_against(scene.render(png("sphere_fur_occluded.png")), viewer)
    scene.set_occlusion(obj, 0.0)
    bpy.context.scene.render.film_transparent = True
    facts["viewer_look_control_occluded"] = darkened
    assert not scene.look_matches(darkened), darkened

# 2. Gravity moves the fur down: tips by exactly gravity_force along world -Z, and the picture's
# lowest fur row drops.
g = motion.get_input(obj, "Gravity")
motion.set_input(obj, "Gravity", 0.0)
p0, layer = scene.evaluated_points(obj)
motion.set_input(obj, "Gravity", g)
p1, _ = scene.evaluated_points(obj)
tips = layer > 0.999
delta = (p1 - p0)[tips]
facts["gravity_force"] = g
facts["tip_drop_mean"] = [float(c) for c in delta.mean(axis=0)]
assert np.allclose(delta.mean(axis=0), (0.0, 0.0, -g), atol=0.02 * g), facts["tip_drop_mean"]
mid = np.abs(layer - 0.5) < 1e-3
drop_mid = float(-(p1 - p0)[mid][:, 2].mean())
facts["mid_layer_drop_over_g"] = drop_mid / g
assert abs(drop_mid / g - 0.125) < 0.01, drop_mid / g  # l^3 at l = 0.5
# A file without _FUR (the layer's copy TEXCOORD_1.x only) droops the same.
without = obj.copy()
without.data = obj.data.copy()
without.data.attributes.remove(without.data.attributes["_FUR"])
bpy.context.scene.collection.objects.link(without)
motion.set_input(without, "Gravity", 0.0)
q0, copy_layer = scene.evaluated_points(without)
motion.set_input(without, "Gravity", g)
q1, _ = scene.evaluated_points(without)
assert np.abs(copy_layer - layer).max() < 1e-4
assert np.allclose(q1 - q0, p1 - p0, atol=1e-3 * g), np.abs((q1 - q0) - (p1 - p0)).max()
bpy.data.objects.remove(without)

# 2b. Wind (its formula is held to the reference by conformance.rs): a steady wind blows the tips
# along its direction, the same at every frame; a gusting one moves them between frames. Growth
# 0 deletes the fur above the skin; growth 1 is the default picture.
sc = bpy.context.scene
motion.set_input(obj, "Gravity", 0.0)
still, _ = scene.evaluated_points(obj)
motion.set_input(obj, "Wind Direction", (1.0, 0.0, 0.0))
motion.set_input(obj, "Wind Strength", g)
motion.set_input(obj, "Wind Gust Hz", 0.0)
sc.frame_set(1)
w1, _ = scene.evaluated_points(obj)
sc.frame_set(30)
w2, _ = scene.evaluated_points(obj)
facts["steady_wind_tip_push_over_strength"] = float((w1 - still)[tips][:, 0].mean() / g)
assert np.abs(w1 - w2).max() == 0.0, "a steady wind changed with the frame"
assert facts["steady_wind_tip_push_over_strength"] > 0.3, facts
motion.set_input(obj, "Wind Gust Hz", 0.5)
sc.frame_set(1)
v1, _ = scene.evaluated_points(obj)
sc.frame_set(35)
v2, _ = scene.evaluated_points(obj)
facts["gust_tip_change_over_strength"] = float(np.abs(v1 - v2)[tips].max() / g)
assert facts["gust_tip_change_over_strength"] > 0.1, facts
sc.frame_set(1)
motion.set_input(obj, "Wind Strength", 0.0)
motion.set_input(obj, "Growth", 0.0)
bare, bare_layer = scene.evaluated_points(obj)
facts["growth_0_vertices"] = [len(bare), len(still)]
assert len(bare) < len(still) and (len(bare) == 0 or bare_layer.max() == 0.0), facts
motion.set_input(obj, "Growth", 1.0)
full, _ = scene.evaluated_points(obj)
assert np.abs(full - still).max() == 0.0, "growth 1 moved the fur"
motion.set_input(obj, "Gravity", g)

heavy = 20.0 * g
motion.set_input(obj, "Gravity", heavy)
hanging = scene.render(png("sphere_gravity.png"))
motion.set_input(obj, "Gravity", g)
# Fur (alpha) below the skin's silhouette grows, above it shrinks.
below, above = scene.alpha_outside_rows(fur, skin), scene.alpha_outside_rows(hanging, skin)
facts["fur_alpha_below_above_default"] = below
facts["fur_alpha_below_above_heavy"] = above
assert above[0] > 1.5 * below[0] and above[1] < 0.7 * below[1], facts

# 3. Lag: the object moves along +X; the tips trail along -X by movement_scale x velocity x l^3.
sc = bpy.context.scene
sc.frame_start, sc.frame_end = 1, 25
obj.location = (0.0, 0.0, 0.0)
obj.keyframe_insert("location", frame=1)
obj.location = (2.0, 0.0, 0.0)
obj.keyframe_insert("location", frame=25)
for fc in scene.fcurves_of(obj, "location"):
    for k in fc.keyframe_points:
        k.interpolation = "LINEAR"
motion.set_input(obj, "Gravity", 0.0)
top = motion.bake_velocity(sc, obj)
fps = sc.render.fps / sc.render.fps_base
facts["lag_top_speed"] = top
assert abs(top - 2.0 * fps / 24.0) < 1e-3, top
sc.frame_set(13)
moving, _ = scene.evaluated_points(obj)
v = np.array(motion.get_input(obj, "Velocity"))
offset = (moving - np.array(obj.matrix_world.translation)) - (p0 - 0.0)
trail = offset[tips].mean(axis=0)
ms = motion.get_input(obj, "Movement Scale")
facts["lag_velocity"] = [float(c) for c in v]
facts["lag_tip_offset_mean"] = [float(c) for c in trail]
assert v[0] > 0.5 * top and abs(v[1]) < 1e-6 and abs(v[2]) < 1e-6, v
assert trail[0] < -0.5 * ms * v[0] and trail[0] > -1.05 * ms * v[0], (trail, ms, v)
assert abs(trail[1]) < 0.05 * abs(trail[0]) and abs(trail[2]) < 0.05 * abs(trail[0]), trail

# 4. Without the render settings Cycles runs out of transparent bounces: the UI warns, and the
# fur renders black. The operator's default avoids it.
obj = setup(strands_glb, adjust_render_settings=False)
from furbake_blender import render as fur_render  # noqa: E402
gap = fur_render.shortfall(bpy.context.scene)
facts["shortfall_default_scene"] = gap
assert gap is not None and gap[1] == 8 and gap[0] >= 64, gap
black = scene.render(png("sphere_8_bounces.png"))
lum_black = float(scene.luminance(black[scene.coverage(black)][:, :3]).mean())
lum_ok = float(scene.luminance(fur[covered][:, :3]).mean())
facts["luminance_8_bounces"], facts["luminance_set"] = lum_black, lum_ok
assert lum_black < 0.5 * lum_ok, (lum_black, lum_ok)

# 5. Classic noise (the alpha fit): fur beyond the skin, not black.
obj = setup(classic_glb)
cfur = scene.render(png("classic_fur.png"))
scene.hide_fur(obj)
cskin = scene.render(png("classic_skin.png"))
conly = scene.fur_only(cfur, cskin)
facts["classic_fur_only_px"] = int(conly.sum())
facts["classic_fur_only_luminance"] = float(scene.luminance(cfur[conly][:, :3]).mean())
assert conly.sum() > 50 and facts["classic_fur_only_luminance"] > 0.05, facts

facts["seconds"] = time.time() - started
scene.report(**facts)
