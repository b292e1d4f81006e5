"""Imports each file given with Blender's stock glTF importer and with the add-on's operator,
under this process's PYTHONHASHSEED. Reports whether each import finished and what the
operator found. Exit code 1 when the operator's import fails."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene  # noqa: E402
from scene import bpy, np  # noqa: E402

results = {}
failed = False
for path in sys.argv[1:]:
    scene.fresh()
    try:
        stock = bpy.ops.import_scene.gltf(filepath=path) == {"FINISHED"}
    except RuntimeError:
        stock = False
    scene.fresh()
    entry = {"stock": stock}
    try:
        furs = scene.import_fur(path)
        mesh = furs[0].data
        layer = scene.layer_values(mesh)
        lengths = np.ones(1)
        if "_FUR_DIRECTION" in mesh.attributes:
            direction = np.empty(len(mesh.vertices) * 3, dtype=np.float32)
            mesh.attributes["_FUR_DIRECTION"].data.foreach_get("vector", direction)
            lengths = np.linalg.norm(direction.reshape(-1, 3), axis=1)
        entry.update(furbake=True, fur_objects=len(furs), layer_min=float(layer.min()),
                     layer_max=float(layer.max()), direction_length_min=float(lengths.min()),
                     direction_length_max=float(lengths.max()))
        # The arrays line up: the layer holds k / N, _FUR_DIRECTION (if any) unit vectors.
        shells = furs[0]["furbake_shells"]
        on_grid = np.abs(layer * shells - np.round(layer * shells)).max()
        entry["layer_off_grid"] = float(on_grid)
        if on_grid > 1e-3 or abs(lengths.min() - 1.0) > 1e-3 or abs(lengths.max() - 1.0) > 1e-3:
            failed = True
    except Exception as e:  # noqa: BLE001 (reported, then the exit code fails the test)
        entry.update(furbake=False, error=str(e)[-300:])
        failed = True
    results[os.path.basename(path)] = entry
scene.report(seed=os.environ.get("PYTHONHASHSEED"), files=results)
sys.exit(1 if failed else 0)
