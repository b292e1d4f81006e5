"""The viewer's preview rig in Blender: its camera framing, sun, sky and tone curve, so that a
Cycles render of a furbake file can be set beside `furbake view --screenshot`.

- camera: crates/furbake-technique/src/scene.rs `Orbit::framing` (azimuth, elevation, distance
  in bounding radii, vertical field of view), around the objects' world bounds;
- sun: `SUN_AZIMUTH_DEG`, `SUN_ELEVATION_DEG`, `SUN_RADIANCE`. The viewer's direct term is
  `albedo * radiance * N.L`; a Blender sun of strength E gives `albedo * E / pi * N.L`;
- world: the viewer's default sky (`SkyGradient`: `SKY_ZENITH`, `SKY_HORIZON`, `SKY_GROUND`,
  the ambient its SH projects) for every ray but camera rays, which see `CLEAR_COLOUR`;
- tone curve: the viewer's `tonemap_aces` (Narkowicz's fit, fur_functions.wgsl) in the
  compositor, then the Standard view transform (the sRGB transfer, as the viewer's sRGB
  target). None of Blender's view transforms is that curve: on the demo sphere AgX renders
  0.85x its luminance, Standard 0.90x, ACES 1.3 0.76x.
"""

import math

import bpy
from mathutils import Vector

from . import technique

RIG_NAME = "furbake viewer"
TONE_CURVE_GROUP = "furbake tone curve"
# tonemap_aces: saturate(x (A x + B) / (x (C x + D) + E)).
ACES = (2.51, 0.03, 2.43, 0.59, 0.14)


def gltf_to_blender(v):
    """glTF's Y-up axes to Blender's Z-up (as the glTF importer converts)."""
    return Vector((v[0], -v[2], v[1]))


def viewer_direction(azimuth_deg, elevation_deg):
    """scene.rs `direction_from_angles`, in Blender's axes."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    return gltf_to_blender((math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az)))


def world_bounds(objects):
    """World bounds of the objects as the viewer frames them: their shells undisplaced (the
    motion modifier off), a skinned mesh in the pose its armature shows."""
    from .motion import MODIFIER_NAME
    lo, hi = Vector((math.inf,) * 3), Vector((-math.inf,) * 3)
    off = [m for o in objects for m in o.modifiers if m.name == MODIFIER_NAME and m.show_viewport]
    for m in off:
        m.show_viewport = False
    try:
        dg = bpy.context.evaluated_depsgraph_get()
        for obj in objects:
            ev = obj.evaluated_get(dg)
            for c in ev.bound_box:
                p = ev.matrix_world @ Vector(c)
                lo = Vector(map(min, lo, p))
                hi = Vector(map(max, hi, p))
    finally:
        for m in off:
            m.show_viewport = True
    return lo, hi


def _camera(scene, objects, azimuth, elevation, distance):
    lo, hi = world_bounds(objects)
    centre, radius = (lo + hi) * 0.5, max((hi - lo).length * 0.5, 1e-3)
    distance = distance if distance is not None else technique.CAMERA_DISTANCE_RADII * radius
    data = bpy.data.cameras.new(RIG_NAME + " camera")
    data.sensor_fit = "VERTICAL"
    data.angle_y = math.radians(technique.CAMERA_FOV_Y_DEG)
    data.clip_start = distance * 0.01
    data.clip_end = distance * 10.0 + radius * 40.0
    cam = bpy.data.objects.new(RIG_NAME + " camera", data)
    scene.collection.objects.link(cam)
    cam.location = centre + viewer_direction(azimuth, elevation) * distance
    cam.rotation_euler = (centre - cam.location).to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam
    return cam


def _sun(scene):
    radiance = technique.SUN_RADIANCE
    top = max(radiance)
    data = bpy.data.lights.new(RIG_NAME + " sun", "SUN")
    data.color = tuple(c / top for c in radiance)
    data.energy = top * math.pi
    data.angle = math.radians(0.5)
    sun = bpy.data.objects.new(RIG_NAME + " sun", data)
    scene.collection.objects.link(sun)
    direction = viewer_direction(technique.SUN_AZIMUTH_DEG, technique.SUN_ELEVATION_DEG)
    sun.rotation_euler = direction.to_track_quat("Z", "Y").to_euler()
    return sun


def _sky(scene):
    """SkyGradient::radiance: above the horizon lerp(horizon, zenith, sqrt(y)), below it
    lerp(horizon, ground, min(-4 y, 1)), y the direction's glTF up (Blender's z)."""
    world = bpy.data.worlds.new(RIG_NAME + " sky")
    scene.world = world
    world.use_nodes = True
    nt = world.node_tree
    nt.nodes.clear()

    def math_node(op, a, b=None):
        n = nt.nodes.new("ShaderNodeMath")
        n.operation = op
        for i, x in enumerate((a, b)):
            if isinstance(x, float):
                n.inputs[i].default_value = x
            elif x is not None:
                nt.links.new(x, n.inputs[i])
        return n.outputs[0]

    def lerp(factor, a, b):
        n = nt.nodes.new("ShaderNodeMix")
        n.data_type = "RGBA"
        n.clamp_factor = True
        nt.links.new(factor, n.inputs["Factor"])
        for socket, x in ((n.inputs[6], a), (n.inputs[7], b)):
            if isinstance(x, tuple):
                socket.default_value = x + (1.0,)
            else:
                nt.links.new(x, socket)
        return n.outputs[2]

    coords = nt.nodes.new("ShaderNodeTexCoord")
    xyz = nt.nodes.new("ShaderNodeSeparateXYZ")
    nt.links.new(coords.outputs["Generated"], xyz.inputs[0])
    y = xyz.outputs["Z"]
    upper = lerp(math_node("SQRT", math_node("MAXIMUM", y, 0.0)),
                 technique.SKY_HORIZON, technique.SKY_ZENITH)
    lower = lerp(math_node("MINIMUM", math_node("MULTIPLY", y, -4.0), 1.0),
                 technique.SKY_HORIZON, technique.SKY_GROUND)
    sky = nt.nodes.new("ShaderNodeBackground")
    nt.links.new(lerp(math_node("GREATER_THAN", y, 0.0), lower, upper), sky.inputs["Color"])
    clear = nt.nodes.new("ShaderNodeBackground")
    # The viewer clears to CLEAR_COLOUR without its tone curve: camera rays see what the tone
    # curve maps to it.
    clear.inputs["Color"].default_value = tuple(untonemapped(c) for c in technique.CLEAR_COLOUR) + (1.0,)
    path = nt.nodes.new("ShaderNodeLightPath")
    mix = nt.nodes.new("ShaderNodeMixShader")
    nt.links.new(path.outputs["Is Camera Ray"], mix.inputs["Fac"])
    nt.links.new(sky.outputs[0], mix.inputs[1])
    nt.links.new(clear.outputs[0], mix.inputs[2])
    out = nt.nodes.new("ShaderNodeOutputWorld")
    nt.links.new(mix.outputs[0], out.inputs["Surface"])
    return world


def untonemapped(y):
    """The linear x that tonemap_aces maps to y in [0, 1): the root of
    (C y - A) x^2 + (D y - B) x + E y = 0 in x >= 0."""
    a, b, c, d, e = ACES
    qa, qb, qc = c * y - a, d * y - b, e * y
    return (-qb - math.sqrt(qb * qb - 4 * qa * qc)) / (2 * qa)


def tone_curve(scene):
    """The viewer's tonemap_aces on the render (the compositor), shown through Standard."""
    group = bpy.data.node_groups.new(TONE_CURVE_GROUP, "CompositorNodeTree")
    group.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
    a, b, c, d, e = ACES
    layers = group.nodes.new("CompositorNodeRLayers")
    x = layers.outputs["Image"]

    def vmath(op, *inputs):
        n = group.nodes.new("ShaderNodeVectorMath")
        n.operation = op
        for i, v in enumerate(inputs):
            if isinstance(v, float):
                n.inputs[i].default_value = (v, v, v)
            else:
                group.links.new(v, n.inputs[i])
        return n.outputs[0]

    numerator = vmath("MULTIPLY", x, vmath("MULTIPLY_ADD", x, a, b))
    denominator = vmath("MULTIPLY_ADD", x, vmath("MULTIPLY_ADD", x, c, d), e)
    mapped = vmath("MAXIMUM", vmath("MINIMUM", vmath("DIVIDE", numerator, denominator), 1.0), 0.0)
    # The film's alpha (transparent film) passes unchanged.
    set_alpha = group.nodes.new("CompositorNodeSetAlpha")
    group.links.new(mapped, set_alpha.inputs["Image"])
    group.links.new(layers.outputs["Alpha"], set_alpha.inputs["Alpha"])
    out = group.nodes.new("NodeGroupOutput")
    group.links.new(set_alpha.outputs[0], out.inputs["Image"])
    scene.compositing_node_group = group
    scene.render.use_compositing = True
    scene.view_settings.view_transform = "Standard"
    scene.view_settings.look = "None"
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    return group


def rig(scene, objects, azimuth=technique.CAMERA_AZIMUTH_DEG,
        elevation=technique.CAMERA_ELEVATION_DEG, distance=None):
    """The viewer's camera (`furbake view --camera AZ,EL[,DIST]`: DIST in mesh units, default
    CAMERA_DISTANCE_RADII bounding radii), sun, sky and tone curve for `objects`."""
    cam = _camera(scene, objects, azimuth, elevation, distance)
    sun = _sun(scene)
    _sky(scene)
    tone_curve(scene)
    return cam, sun


class SCENE_OT_furbake_preview_rig(bpy.types.Operator):
    """Add the furbake viewer's camera, sun, sky and tone curve, framing the scene's fur"""

    bl_idname = "scene.furbake_preview_rig"
    bl_label = "Add the viewer's preview rig"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        from . import render
        objects = render.fur_objects(context.scene)
        if not objects:
            self.report({"ERROR"}, "furbake: no fur in the scene to frame")
            return {"CANCELLED"}
        rig(context.scene, objects)
        self.report({"INFO"}, "furbake: the viewer's camera, sun, sky and tone curve")
        return {"FINISHED"}
