"""The demo sphere in EEVEE, headless (pip's `bpy` on Mesa's llvmpipe through EGL): the fur
renders (beyond the skin's silhouette, not black) with our viewer's silhouette.

usage: check_eevee.py GLB OUT_DIR [VIEWER_PNG]. VIEWER_PNG: `furbake view --screenshot --size
200x200 --camera 30,15` of GLB. EEVEE's shadows are off: llvmpipe takes minutes per frame on
their virtual shadow maps (the fur casts none in the viewer either). Asserts; the Rust test
reads the FURBAKE_RESULT line and the exit code."""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene  # noqa: E402
from scene import bpy, np  # noqa: E402

glb, out = sys.argv[1], sys.argv[2]
viewer_png = sys.argv[3] if len(sys.argv) > 3 else None
SIZE = 200
facts = {}
started = time.time()

scene.fresh()
obj = scene.import_fur(glb)[0]
scene.viewer_camera_and_light([obj])
scene.cycles(SIZE, 1)
sc = bpy.context.scene
sc.render.engine = "BLENDER_EEVEE"
sc.eevee.taa_render_samples = 1
sc.eevee.use_shadows = False
fur = scene.render(os.path.join(out, "eevee_fur.png"))
scene.hide_fur(obj)
skin = scene.render(os.path.join(out, "eevee_skin.png"))
only = scene.fur_only(fur, skin)
facts["coverage_fur_px"] = int(scene.coverage(fur).sum())
facts["coverage_skin_px"] = int(scene.coverage(skin).sum())
facts["fur_only_px"] = int(only.sum())
facts["fur_only_luminance"] = float(scene.luminance(fur[only][:, :3]).mean()) if only.any() else 0.0
assert facts["coverage_fur_px"] > facts["coverage_skin_px"] and facts["fur_only_px"] > 100, facts
assert facts["fur_only_luminance"] > 0.05, facts
if viewer_png:
    v_mask = scene.viewer_mask(scene.load_rgba(viewer_png))
    c_mask = scene.coverage(fur)
    facts["viewer_iou"] = float((v_mask & c_mask).sum() / (v_mask | c_mask).sum())
    assert facts["viewer_iou"] > 0.9, facts
facts["seconds"] = time.time() - started
scene.report(**facts)
