"""Shared set-up for the Blender tests: the add-on, a clean scene, the viewer's camera and
light, a small Cycles render, and pixel statistics. Run by tests/blender_port.rs through the
python3 that has pip's `bpy`."""

import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "engines", "blender"))

import bpy  # noqa: E402
import numpy as np  # noqa: E402

import furbake_blender  # noqa: E402
from furbake_blender import material as fur_material  # noqa: E402
from furbake_blender import motion  # noqa: E402
from furbake_blender import preview  # noqa: E402
from furbake_blender import technique  # noqa: E402


def fresh():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    try:
        furbake_blender.register()
    except ValueError:
        pass  # already registered in this process


def import_fur(path, **options):
    result = bpy.ops.import_scene.furbake(filepath=path, **options)
    assert result == {"FINISHED"}, result
    furs = [o for o in bpy.context.scene.objects if o.get("furbake_shells")]
    assert furs, "no fur object after importing %s" % path
    return furs


def viewer_camera_and_light(objects, azimuth=technique.CAMERA_AZIMUTH_DEG,
                            elevation=technique.CAMERA_ELEVATION_DEG, distance=None):
    """The add-on's preview rig: a camera, sun, sky and tone curve as `furbake view` has for
    these objects (`--camera AZ,EL[,DIST]`)."""
    return preview.rig(bpy.context.scene, objects, azimuth, elevation, distance)


def cycles(size=200, samples=16, transparent=True):
    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.use_adaptive_sampling = False
    scene.render.resolution_x = scene.render.resolution_y = size
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = transparent
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"


def render(path):
    bpy.context.scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    return load_rgba(path)


def load_rgba(path):
    """Pixels as an (h, w, 4) float array in [0, 1], top row first (display-encoded)."""
    img = bpy.data.images.load(path, check_existing=False)
    w, h = img.size
    px = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(px)
    bpy.data.images.remove(img)
    return px.reshape(h, w, 4)[::-1]


def hide_fur(obj, hidden=True):
    """Makes the fur material fully transparent (the skin alone) or restores it."""
    for slot in obj.material_slots:
        m = slot.material
        if m is not None and m.get("furbake_material"):
            nt = m.node_tree
            mix = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeMixShader")
            group = next(n for n in nt.nodes if n.bl_idname == "ShaderNodeGroup")
            if hidden:
                for link in list(mix.inputs["Fac"].links):
                    nt.links.remove(link)
                mix.inputs["Fac"].default_value = 0.0
            else:
                nt.links.new(group.outputs["Alpha"], mix.inputs["Fac"])


def coverage(rgba, threshold=0.5):
    return rgba[..., 3] > threshold


def report(**values):
    """One JSON line the Rust test reads."""
    print("FURBAKE_RESULT " + json.dumps(values), flush=True)


def evaluated_points(obj):
    """World positions and layers of the evaluated (modified) mesh's vertices."""
    dg = bpy.context.evaluated_depsgraph_get()
    ev = obj.evaluated_get(dg)
    mesh = ev.to_mesh()
    n = len(mesh.vertices)
    co = np.empty(n * 3, dtype=np.float64)
    mesh.vertices.foreach_get("co", co)
    layer = layer_values(mesh)
    m = np.array(ev.matrix_world)
    co = co.reshape(n, 3) @ m[:3, :3].T + m[:3, 3]
    ev.to_mesh_clear()
    return co, layer


def fur_directions(mesh):
    """`_FUR` per vertex, (n, 3): version 3's FLOAT_VECTOR, or version 2's FLOAT_COLOR without
    its w; zero on vertices that have none (the skin's)."""
    n = len(mesh.vertices)
    attribute = mesh.attributes["_FUR"]
    if attribute.data_type == "FLOAT_COLOR":
        fur = np.empty(n * 4, dtype=np.float32)
        attribute.data.foreach_get("color", fur)
        return fur.reshape(n, 4)[:, :3].copy()
    fur = np.empty(n * 3, dtype=np.float32)
    attribute.data.foreach_get("vector", fur)
    return fur.reshape(n, 3)


def layer_values(mesh):
    """Each vertex's layer: TEXCOORD_1.x (UVMap.001, per corner; versions 2 and 3: on the
    vertices with a `_FUR`, 0 elsewhere), or `_LAYER` (version 1)."""
    n = len(mesh.vertices)
    layer = np.zeros(n, dtype=np.float32)
    if "_LAYER" in mesh.attributes:
        mesh.attributes["_LAYER"].data.foreach_get("value", layer)
        return layer
    uv = np.empty(len(mesh.loops) * 2, dtype=np.float32)
    mesh.uv_layers["UVMap.001"].data.foreach_get("uv", uv)
    corner_vert = np.empty(len(mesh.loops), dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", corner_vert)
    layer[corner_vert] = uv.reshape(-1, 2)[:, 0]
    if "_FUR" in mesh.attributes:
        layer[np.linalg.norm(fur_directions(mesh), axis=1) < 0.5] = 0.0
    return layer


def fur_only(fur_rgba, skin_rgba, threshold=0.5):
    """Pixels the fur covers that the skin alone does not."""
    return coverage(fur_rgba, threshold) & ~coverage(skin_rgba, threshold)


def luminance(rgb):
    return rgb[..., 0] * 0.2126 + rgb[..., 1] * 0.7152 + rgb[..., 2] * 0.0722


def srgb_to_lab(srgb):
    """CIE L*a*b* (D65) of display sRGB values in [0, 1], (..., 3)."""
    c = np.asarray(srgb, dtype=np.float64)
    linear = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    m = np.array([[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]])
    xyz = linear @ m.T / np.array([0.95047, 1.0, 1.08883])
    f = np.where(xyz > (6 / 29) ** 3, np.cbrt(xyz), xyz / (3 * (6 / 29) ** 2) + 4 / 29)
    return np.stack([116 * f[..., 1] - 16, 500 * (f[..., 0] - f[..., 1]),
                     200 * (f[..., 1] - f[..., 2])], axis=-1)


def viewer_mask(rgba):
    """The pixels of a picture on an opaque background (a `furbake view --screenshot`, or a
    render with the preview rig's clear colour) that differ from its corner."""
    return np.abs(rgba[..., :3] - rgba[0:1, 0:1, :3]).max(axis=2) > 0.05


def look_against(render_rgba, viewer_rgba):
    """How a render (opaque film: the fur's edges over the background, as the viewer blends
    them) looks beside the viewer's screenshot of it, over the pixels both cover: IoU of the
    masks, mean luminance (display values, 0..255) and its ratio, ΔE76 of the mean colours, and
    the largest chromaticity difference (hue)."""
    v_mask = viewer_mask(viewer_rgba)
    c_mask = viewer_mask(render_rgba)
    both = v_mask & c_mask
    v, c = viewer_rgba[both][:, :3], render_rgba[both][:, :3]
    v_mean, c_mean = v.mean(axis=0), c.mean(axis=0)
    v_lum, c_lum = 255 * float(luminance(v).mean()), 255 * float(luminance(c).mean())
    return {
        "iou": float(both.sum() / (v_mask | c_mask).sum()),
        "luminance": [c_lum, v_lum],
        "luminance_ratio": c_lum / v_lum,
        "delta_e76": float(np.linalg.norm(srgb_to_lab(c_mean) - srgb_to_lab(v_mean))),
        "hue": float(np.abs(c_mean / c_mean.sum() - v_mean / v_mean.sum()).max()),
        "mean_srgb": [[float(x) for x in c_mean], [float(x) for x in v_mean]],
    }


# What "looks like the viewer" means (issue 24): the fur's luminance within 15 %, its mean colour
# within ΔE76 6, its chromaticity within 0.03.
LOOK_LUMINANCE_RATIO = 0.15
LOOK_DELTA_E = 6.0
LOOK_HUE = 0.03


def look_matches(look):
    return (abs(look["luminance_ratio"] - 1.0) <= LOOK_LUMINANCE_RATIO
            and look["delta_e76"] <= LOOK_DELTA_E and look["hue"] <= LOOK_HUE)


def set_occlusion(obj, weight):
    """The `furbake fur` group's Occlusion weight in the object's fur materials."""
    for slot in obj.material_slots:
        m = slot.material
        if m is not None and m.get("furbake_material"):
            next(n for n in m.node_tree.nodes if n.bl_idname == "ShaderNodeGroup").inputs[
                "Occlusion"].default_value = weight


def alpha_outside_rows(rgba, skin_rgba):
    """(alpha summed below the skin's lowest row, above its highest row)."""
    rows = np.nonzero(coverage(skin_rgba).any(axis=1))[0]
    top, bottom = rows.min(), rows.max()
    return float(rgba[bottom + 1:, :, 3].sum()), float(rgba[:top, :, 3].sum())


def technique_inputs(obj):
    """The `furbake fur` group node's inputs in the object's fur material."""
    for slot in obj.material_slots:
        m = slot.material
        if m is not None and m.get("furbake_material"):
            group = next(n for n in m.node_tree.nodes if n.bl_idname == "ShaderNodeGroup")
            return group.inputs
    raise AssertionError("no furbake fur material on %s" % obj.name)


def fcurves_of(obj, data_path):
    """An object's F-curves for one data path (Blender 5's layered actions)."""
    ad = obj.animation_data
    if ad is None or ad.action is None:
        return []
    out = []
    for layer in ad.action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                out.extend(fc for fc in bag.fcurves if fc.data_path == data_path)
    return out


def upstream(node):
    """Every node feeding `node` (and itself)."""
    seen, stack, out = set(), [node], []
    while stack:
        n = stack.pop()
        if n.name in seen:
            continue
        seen.add(n.name)
        out.append(n)
        stack.extend(s.links[0].from_node for s in n.inputs if s.is_linked)
    return out


def play(obj, action):
    """Plays `action` alone on the armature that deforms `obj` (its NLA tracks muted), over the
    scene's range set to the action's, and keys the fur's lag again through the add-on's
    operator (the import keyed it from what played then): the viewer's clip from its start."""
    arm = obj.parent
    arm.animation_data.action = action
    for track in arm.animation_data.nla_tracks:
        track.mute = True
    sc = bpy.context.scene
    sc.frame_start, sc.frame_end = int(action.frame_range[0]), int(action.frame_range[1])
    bpy.context.view_layer.objects.active = obj
    with bpy.context.temp_override(object=obj, active_object=obj):
        assert bpy.ops.object.furbake_bake_motion() == {"FINISHED"}
    return arm
