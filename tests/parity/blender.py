"""One parity case in Cycles through the add-on (tests/parity/make.sh): the camera and sun of
`furbake view` (tests/blender/scene.py), at a camera azimuth/elevation, a time into an animation
and a gravity scale.
usage: blender.py GLB OUT.png SIZE SAMPLES AZ,EL [ANIMATION TIME] [--gravity-scale K]"""

import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "blender"))
import scene  # noqa: E402
from scene import bpy, motion  # noqa: E402

args = sys.argv[1:]
gravity_scale = 1.0
if "--gravity-scale" in args:
    i = args.index("--gravity-scale")
    gravity_scale = float(args[i + 1])
    del args[i:i + 2]
glb, png, size, samples, camera = args[:5]
azimuth, elevation = (float(x) for x in camera.split(","))
animation, seconds = (args[5], float(args[6])) if len(args) > 6 else (None, 0.0)

scene.fresh()
furs = scene.import_fur(glb)
sc = bpy.context.scene
# Framed as the viewer frames its fur: the shells undisplaced (the add-on's preview rig), skinned
# ones at the skeleton's rest (no action, every pose bone at identity), before the animation is
# set.
for obj in furs:
    arm = obj.parent
    if arm is not None and arm.type == "ARMATURE":
        if arm.animation_data is not None:
            arm.animation_data.action = None
            for track in arm.animation_data.nla_tracks:
                track.mute = True
        for bone in arm.pose.bones:
            bone.matrix_basis.identity()
bpy.context.view_layer.update()
scene.viewer_camera_and_light(furs, azimuth=azimuth, elevation=elevation)
if animation:
    # The clip from its start, as the viewer plays it, with the fur's lag per joint keyed for it.
    action = bpy.data.actions[animation]
    for obj in furs:
        arm = obj.parent
        if arm is not None and arm.animation_data is not None:
            scene.play(obj, action)
# The import's own gravity (the file's shader_defaults, scene units) scaled, on every fur object.
if gravity_scale != 1.0:
    for obj in furs:
        motion.set_input(obj, "Gravity", motion.get_input(obj, "Gravity") * gravity_scale)
frame = seconds * sc.render.fps / sc.render.fps_base
sc.frame_set(int(frame), subframe=frame - int(frame))
scene.cycles(int(size), int(samples), transparent=False)
scene.render(os.path.abspath(png))
