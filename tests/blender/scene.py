"""Shared set-up for the Blender tests: the add-on, a clean scene, the viewer's camera and
light, a small Cycles render, and pixel statistics. Run by tests/blender_port.rs through the
python3 that has pip's `bpy`."""

import json
import math
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "engines", "blender"))

import bpy  # noqa: E402
import numpy as np  # noqa: E402
from mathutils import Vector  # noqa: E402

import furbake_blender  # noqa: E402
from furbake_blender import material as fur_material  # noqa: E402
from furbake_blender import motion  # noqa: E402

# crates/furbake-viewer: OrbitCamera::framing (azimuth 30, elevation 15, 2.8 x the bounding
# radius, 40 degree vertical field of view) and Light::default (azimuth 40, elevation 35,
# radiance (2.6, 2.5, 2.3)); clear colour (0.02, 0.02, 0.025); sky ~ its SkyGradient.
CAMERA_AZIMUTH, CAMERA_ELEVATION, CAMERA_DISTANCE, CAMERA_FOV_Y = 30.0, 15.0, 2.8, 40.0
LIGHT_AZIMUTH, LIGHT_ELEVATION = 40.0, 35.0
LIGHT_RADIANCE = (2.6, 2.5, 2.3)
CLEAR = (0.02, 0.02, 0.025)
SKY = (0.33, 0.36, 0.42)
# Blender 5's default view transform (the user's default scene).
VIEW_TRANSFORM = "AgX"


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


def gltf_to_blender(v):
    """glTF's Y-up axes to Blender's Z-up (as the glTF importer converts)."""
    return Vector((v[0], -v[2], v[1]))


def viewer_direction(azimuth_deg, elevation_deg):
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return gltf_to_blender((math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az)))


def world_bounds(objects):
    points = [o.matrix_world @ Vector(c) for o in objects for c in o.bound_box]
    lo = Vector([min(p[i] for p in points) for i in range(3)])
    hi = Vector([max(p[i] for p in points) for i in range(3)])
    return lo, hi


def viewer_camera_and_light(objects, azimuth=CAMERA_AZIMUTH, elevation=CAMERA_ELEVATION, distance=None):
    """A camera and sun placed as `furbake view` places its own for these objects
    (`--camera AZ,EL[,DIST]`: DIST in mesh units, default 2.8 x the bounding radius)."""
    scene = bpy.context.scene
    lo, hi = world_bounds(objects)
    centre, radius = (lo + hi) * 0.5, (hi - lo).length * 0.5
    distance = distance if distance is not None else CAMERA_DISTANCE * radius
    cam_data = bpy.data.cameras.new("viewer camera")
    cam_data.sensor_fit = "VERTICAL"
    cam_data.angle_y = math.radians(CAMERA_FOV_Y)
    cam_data.clip_start = distance * 0.01
    cam_data.clip_end = radius * 40.0
    cam = bpy.data.objects.new("viewer camera", cam_data)
    scene.collection.objects.link(cam)
    cam.location = centre + viewer_direction(azimuth, elevation) * distance
    cam.rotation_euler = (centre - cam.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam
    sun_data = bpy.data.lights.new("viewer sun", "SUN")
    top = max(LIGHT_RADIANCE)
    sun_data.color = tuple(c / top for c in LIGHT_RADIANCE)
    # The viewer's direct term is albedo * radiance * N.L; a Blender sun of strength E gives
    # albedo * E / pi * N.L.
    sun_data.energy = top * math.pi
    sun_data.angle = math.radians(0.5)
    sun = bpy.data.objects.new("viewer sun", sun_data)
    scene.collection.objects.link(sun)
    sun.rotation_euler = viewer_direction(LIGHT_AZIMUTH, LIGHT_ELEVATION).to_track_quat("Z", "Y").to_euler()
    world = bpy.data.worlds.new("viewer sky")
    scene.world = world
    world.use_nodes = True
    nt = world.node_tree
    bg = nt.nodes["Background"]
    bg.inputs["Color"].default_value = SKY + (1.0,)
    clear = nt.nodes.new("ShaderNodeBackground")
    clear.inputs["Color"].default_value = CLEAR + (1.0,)
    path = nt.nodes.new("ShaderNodeLightPath")
    mix = nt.nodes.new("ShaderNodeMixShader")
    out = nt.nodes["World Output"]
    nt.links.new(path.outputs["Is Camera Ray"], mix.inputs["Fac"])
    nt.links.new(bg.outputs[0], mix.inputs[1])
    nt.links.new(clear.outputs[0], mix.inputs[2])
    nt.links.new(mix.outputs[0], out.inputs["Surface"])
    return cam, sun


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
    try:
        scene.view_settings.view_transform = VIEW_TRANSFORM
    except TypeError:
        pass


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
