"""Renders a furbake file in Cycles through the add-on, at our viewer's camera and light (the
README's picture). usage: render_picture.py GLB OUT.png [SIZE [SAMPLES]]"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene  # noqa: E402
from scene import bpy  # noqa: E402

glb, png = sys.argv[1], sys.argv[2]
size = int(sys.argv[3]) if len(sys.argv) > 3 else 400
samples = int(sys.argv[4]) if len(sys.argv) > 4 else 64
scene.fresh()
furs = scene.import_fur(glb)
scene.viewer_camera_and_light(furs)
scene.cycles(size, samples, transparent=False)
bpy.context.scene.cycles.use_denoising = False
scene.render(os.path.abspath(png))
