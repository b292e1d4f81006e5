"""Groomed fur through the add-on, against our viewer: combed sideways at bake time, then a
steady wind down and half the length at run time (the motion modifier's inputs).

usage: check_groomed.py COMBED_GLB WIND_STRENGTH VIEWER_PNG VIEWER_SKIN_PNG OUT_DIR. VIEWER_PNG is
`furbake view` of the file with the same wind and growth, VIEWER_SKIN_PNG its bare skin
(growth 0), both 200 px at the camera 30,15. Asserts; the Rust test reads FURBAKE_RESULT."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene  # noqa: E402
from scene import bpy, motion, np  # noqa: E402

glb, strength, viewer_png, viewer_skin_png, out = sys.argv[1:6]
strength = float(strength)
facts = {}

scene.fresh()
obj = scene.import_fur(glb)[0]
scene.viewer_camera_and_light([obj])
scene.cycles(200, 8)
bpy.context.scene.render.film_transparent = False


def groom(wind, growth):
    # The file's down is glTF -Y, Blender's -Z.
    motion.set_input(obj, "Wind Direction", (0.0, 0.0, -1.0))
    motion.set_input(obj, "Wind Strength", wind)
    motion.set_input(obj, "Wind Gust Hz", 0.0)
    motion.set_input(obj, "Growth", growth)


def fringe(rgba, skin_rgba):
    """The fur's pixels beyond the bare skin's silhouette."""
    return scene.viewer_mask(rgba) & ~scene.viewer_mask(skin_rgba)


def iou(a, b):
    return float((a & b).sum() / max((a | b).sum(), 1))


viewer, viewer_skin = scene.load_rgba(viewer_png), scene.load_rgba(viewer_skin_png)
want = fringe(viewer, viewer_skin)
scene.hide_fur(obj)
skin = scene.render(os.path.join(out, "groomed_skin.png"))
scene.hide_fur(obj, hidden=False)

groom(strength, 0.5)
groomed = scene.render(os.path.join(out, "groomed.png"))
facts["look"] = scene.look_against(groomed, viewer)
facts["fringe_iou"] = iou(fringe(groomed, skin), want)
facts["fringe_px"] = [int(fringe(groomed, skin).sum()), int(want.sum())]
facts["fringe_ratio"] = facts["fringe_px"][0] / max(facts["fringe_px"][1], 1)

# The control: the same file calm and at full length.
groom(0.0, 1.0)
calm = scene.render(os.path.join(out, "calm.png"))
facts["control_fringe_iou"] = iou(fringe(calm, skin), want)
facts["control_fringe_px"] = int(fringe(calm, skin).sum())
facts["control_fringe_ratio"] = facts["control_fringe_px"] / max(facts["fringe_px"][1], 1)
scene.report(**facts)

# The fringe: how much fur stands beyond the bare skin, which the half length and the wind
# shrink. Its pixels are thin strands two renderers never place alike (IoU about 0.3), so it is
# held by its size: within 30 % of the viewer's (measured 0.82), where the control's is 2.3x.
FRINGE_TOLERANCE = 0.3
assert facts["look"]["iou"] > 0.9, facts
assert scene.look_matches(facts["look"]), facts
assert abs(facts["fringe_ratio"] - 1.0) <= FRINGE_TOLERANCE, facts
assert abs(facts["control_fringe_ratio"] - 1.0) > FRINGE_TOLERANCE, facts
