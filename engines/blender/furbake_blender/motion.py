"""The motion terms as a Geometry Nodes modifier, and the lag's velocity from the animation.

`furbake motion` displaces every shell vertex, in the object's own (mesh) space, by the
technique's offset (fur_functions.wgsl):
    offset = l^3 * (down * gravity_force + m) + wind(l),  m = -velocity * movement_scale * movement_flip
(wind: docs/technique.md "Wind", at the scene's time in seconds, over the strands' roots in
glTF's axes) scaled by the length factor (TEXCOORD_2.x; version 1: the length mask _FUR_MASK.x
when the file has one) and by `growth`, which also moves each shell down its strand to that
fraction of the length (`grow`) and, at 0, deletes the fur (the skin stays); then bounded like
the viewer's
`bound_offset`: the point stays 10 % of its height above the root's tangent plane and moves at
most 2 x its height. `down` is the scene's down (world -Z) brought into the object's space, so
gravity stays "down" however the object is turned. `velocity` is the object's world velocity
(per second), keyframed by `bake_velocity` from the object's animated motion frame to frame and
filtered by the viewer's spring-damper, so the fur overshoots and settles as in the viewer.

A skinned object's fur also lags each joint's own motion, as the viewer's (skeleton.rs
`SkinMotion`): the `furbake joint lag` modifier (between the Armature modifier and this one)
blends, per vertex, its joints' spring-filtered rates of change of their deformation matrices
(keyed by `joint_lag.bake`, in the object's space) into four point attributes, the columns of
the blended rate per bounding radius (the viewer's lag unit); this group applies them to the
root's rest position (Blender's `rest_position`) and adds that velocity to `velocity`. Skinning is
linear in the matrices and the spring is a linear filter, so this is the spring-filtered
velocity of each vertex: legs and tail lag on their own.
"""

import math

import bpy
import numpy as np

from . import format as fmt
from . import technique
from .nodes import NodeBuilder, group_socket, modifier_group

GROUP_NAME = "furbake motion"
MODIFIER_NAME = "furbake motion"
# What the group's nodes do; a group built by an older add-on (a lower number) is rebuilt.
GROUP_VERSION = 2
JOINT_MODIFIER_NAME = "furbake joint lag"
# One group per object (its joints are its own): this prefix and the object's name.
JOINT_GROUP_PREFIX = "furbake joint lag: "
# The point attributes the joint-lag modifier writes for the motion group: the blended rate's
# four columns (the derivatives of the x, y, z axes and of the translation), per bounding
# radius; and Blender's own attribute holding the positions before the modifiers.
LAG_COLUMNS = ("furbake_lag_x", "furbake_lag_y", "furbake_lag_z", "furbake_lag_t")
REST_POSITION = "rest_position"
# The joint-lag modifier's inputs per joint: one 3-vector per column of the rate.
COLUMN_INPUTS = ("X rate", "Y rate", "Z rate", "T rate")
# fur_functions.wgsl's MIN_HEIGHT_FRACTION and BEND_CAP, and the spring-damper's constants
# (crates/furbake-technique/src/spring.rs): technique.py, generated from the Rust.
MIN_HEIGHT_FRACTION = technique.MIN_HEIGHT_FRACTION
BEND_CAP = technique.BEND_CAP

# Modifier panel inputs: (name, socket type, description).
INPUTS = (
    ("Gravity", "NodeSocketFloat", "gravity_force: droop at the tips, in mesh units"),
    ("Down", "NodeSocketVector", "the scene's down direction (world space)"),
    ("Movement Scale", "NodeSocketFloat", "movement_scale: lag offset per unit of velocity"),
    ("Movement Flip", "NodeSocketVector", "movement_flip: per-axis sign of the lag (x, y, z)"),
    ("Velocity", "NodeSocketVector", "object velocity (world units / s); keyframed by "
                                     "'Update fur lag from animation'"),
    ("Fur Length", "NodeSocketFloat", "total fur length in mesh units (bounds the bend)"),
    ("Wind Direction", "NodeSocketVector", "wind_direction: where the wind blows (world space)"),
    ("Wind Strength", "NodeSocketFloat", "wind_strength: sway at the tips in a full gust, in mesh units"),
    ("Wind Gust Hz", "NodeSocketFloat", "wind_gust_hz: how fast the gusts change (0: steady)"),
    ("Wind Turbulence Scale", "NodeSocketFloat",
     "wind_turbulence_scale: size of the turbulence eddies, in mesh units (0: none)"),
    ("Growth", "NodeSocketFloat", "growth: visible fraction of the fur length (0: bare skin)"),
)


def blender_axes(v):
    """A glTF (Y-up) vector in Blender's axes (Z-up), as the importer converts the file."""
    return (v[0], -v[2], v[1])


def motion_group():
    def current(group):
        have = {i.name for i in group.interface.items_tree if i.item_type == "SOCKET"}
        return (all(name in have for name, _, _ in INPUTS)
                and group.get("furbake_version", 1) >= GROUP_VERSION)

    # A group from an older add-on (without the wind, growth or joint lag) is rebuilt.
    group, build = modifier_group(GROUP_NAME, current)
    if not build:
        return group
    group["furbake_version"] = GROUP_VERSION
    defaults = {
        "Down": (0.0, 0.0, -1.0), "Movement Flip": (1.0, 1.0, 1.0),
        "Wind Direction": blender_axes(technique.DEFAULTS["wind_direction"]),
        "Wind Strength": technique.DEFAULTS["wind_strength"],
        "Wind Gust Hz": technique.DEFAULTS["wind_gust_hz"],
        "Wind Turbulence Scale": technique.DEFAULTS["wind_turbulence_scale"],
        "Growth": technique.DEFAULTS["growth"],
    }
    for name, kind, description in INPUTS:
        group_socket(group, name, "INPUT", kind, defaults.get(name), description=description)

    b = NodeBuilder(group)
    gi = b.node("NodeGroupInput")
    go = b.node("NodeGroupOutput")

    # The layer: TEXCOORD_1.x on the fur's vertices (versions 2 and 3), those whose _FUR (the
    # unit direction; Blender gives 0 where a vertex has none) is set, so a skin merged into the
    # same mesh with a TEXCOORD_1 of its own stays put; else _LAYER (version 1), else
    # TEXCOORD_1.x in a file without either.
    def named(name, data_type):
        n = b.node("GeometryNodeInputNamedAttribute", data_type=data_type)
        n.inputs["Name"].default_value = name
        return n

    def switch(condition, if_true, if_false):
        n = b.node("GeometryNodeSwitch", input_type="FLOAT")
        b.link(condition, n.inputs["Switch"])
        b.set_input(n.inputs["True"], if_true)
        b.set_input(n.inputs["False"], if_false)
        return n.outputs[0]

    fur = named(fmt.FUR, "FLOAT_VECTOR")
    on_fur = b.node("FunctionNodeCompare", data_type="FLOAT", operation="GREATER_THAN")
    b.link(b.vmath("LENGTH", fur.outputs["Attribute"]), on_fur.inputs["A"])
    on_fur.inputs["B"].default_value = 0.5
    layer = named(fmt.LAYER, "FLOAT")
    copy = named(fmt.UV_LAYER_COPY, "FLOAT_VECTOR")
    copy_x = b.node("ShaderNodeSeparateXYZ", {0: copy.outputs["Attribute"]}).outputs["X"]
    fur_layer = switch(on_fur.outputs["Result"], copy_x, 0.0)
    l = switch(fur.outputs["Exists"], fur_layer,
               switch(layer.outputs["Exists"], layer.outputs["Attribute"], copy_x))
    # The length factor: TEXCOORD_2.x (version 2; 0 on the skin, whose layer is 0 anyway),
    # _FUR_MASK.x (version 1 with masks), else 1.
    factors = named(fmt.UV_FACTORS, "FLOAT_VECTOR")
    factors_x = b.node("ShaderNodeSeparateXYZ", {0: factors.outputs["Attribute"]}).outputs["X"]
    mask = named(fmt.FUR_MASK, "FLOAT_VECTOR")
    mask_x = b.node("ShaderNodeSeparateXYZ", {0: mask.outputs["Attribute"]}).outputs["X"]
    has_factors = b.node("FunctionNodeBooleanMath", operation="AND")
    b.link(fur.outputs["Exists"], has_factors.inputs[0])
    b.link(factors.outputs["Exists"], has_factors.inputs[1])
    length_scale = switch(mask.outputs["Exists"], mask_x,
                          switch(has_factors.outputs[0], factors_x, 1.0))

    # World to object space, for directions.
    self_object = b.node("GeometryNodeSelfObject")
    info = b.node("GeometryNodeObjectInfo", transform_space="ORIGINAL")
    b.link(self_object.outputs[0], info.inputs["Object"])
    inverse = b.node("FunctionNodeInvertMatrix", {0: info.outputs["Transform"]}).outputs["Matrix"]

    def to_object(direction):
        n = b.node("FunctionNodeTransformDirection")
        b.link(direction, n.inputs["Direction"])
        b.link(inverse, n.inputs["Transform"])
        return n.outputs[0]

    down = b.vmath("NORMALIZE", to_object(gi.outputs["Down"]))
    l3 = b.mul(b.mul(l, l), l)
    # The strand's direction is the deformed surface's normal (it follows an armature;
    # _FUR.xyz does not); its root is that far below the vertex.
    direction = b.node("GeometryNodeInputNormal").outputs["Normal"]
    full_height = b.mul(b.mul(gi.outputs["Fur Length"], l), length_scale)
    position = b.node("GeometryNodeInputPosition").outputs["Position"]
    root = b.vmath("SUBTRACT", position, b.scale(direction, full_height))

    # The joint lag (skin_shell's `lag * vec4(root, 1)`): the blended rate's columns, which
    # the joint-lag modifier wrote (0 without one), applied to the root's rest position, that
    # is the rest position less the strand in its rest direction (_FUR, in glTF's axes).
    rest = named(REST_POSITION, "FLOAT_VECTOR").outputs["Attribute"]
    fur_xyz = b.node("ShaderNodeSeparateXYZ", {0: fur.outputs["Attribute"]})
    fur_blender = b.node("ShaderNodeCombineXYZ")
    b.link(fur_xyz.outputs["X"], fur_blender.inputs["X"])
    b.link(b.mul(fur_xyz.outputs["Z"], -1.0), fur_blender.inputs["Y"])
    b.link(fur_xyz.outputs["Y"], fur_blender.inputs["Z"])
    rest_root = b.vmath("SUBTRACT", rest, b.scale(b.vmath("NORMALIZE", fur_blender.outputs[0]),
                                                  full_height))
    rest_xyz = b.node("ShaderNodeSeparateXYZ", {0: rest_root})
    joint_velocity = named(LAG_COLUMNS[3], "FLOAT_VECTOR").outputs["Attribute"]
    for column, axis in zip(LAG_COLUMNS[:3], "XYZ"):
        rate = named(column, "FLOAT_VECTOR").outputs["Attribute"]
        joint_velocity = b.vmath("ADD", joint_velocity, b.scale(rate, rest_xyz.outputs[axis]))

    velocity = b.vmath("ADD", to_object(gi.outputs["Velocity"]), joint_velocity)
    m = b.vmath("MULTIPLY", b.scale(velocity, b.mul(gi.outputs["Movement Scale"], -1.0)),
                gi.outputs["Movement Flip"])

    # wind: wind_gust(phase) + wind_turbulence(p, phase, scale), phase = 2 pi gust_hz t, with p
    # the root in glTF's axes (the file's mesh space, where the other renderers take it).
    seconds = b.node("GeometryNodeInputSceneTime").outputs["Seconds"]
    phase = b.mul(b.mul(seconds, gi.outputs["Wind Gust Hz"]), 2.0 * math.pi)
    gust = b.add(0.7, b.mul(0.3, b.add(b.mul(0.6, b.math("SINE", phase)),
                                       b.mul(0.4, b.math("SINE", b.add(b.mul(phase, 2.3), 1.3))))))
    xyz = b.node("ShaderNodeSeparateXYZ", {0: root})
    p_gltf = b.node("ShaderNodeCombineXYZ")
    b.link(xyz.outputs["X"], p_gltf.inputs["X"])
    b.link(xyz.outputs["Z"], p_gltf.inputs["Y"])
    b.link(b.mul(xyz.outputs["Y"], -1.0), p_gltf.inputs["Z"])
    eddy = gi.outputs["Wind Turbulence Scale"]
    q = b.scale(p_gltf.outputs[0], b.div(1.0, b.maximum(eddy, 1e-20)))
    wave_a = b.math("SINE", b.add(b.vmath("DOT_PRODUCT", q, (1.0, 0.6, 1.7)), phase))
    wave_b = b.math("SINE", b.add(b.sub(b.vmath("DOT_PRODUCT", q, (-0.8, 1.3, 0.5)),
                                        b.mul(phase, 1.3)), 2.1))
    has_eddies = b.node("FunctionNodeCompare", data_type="FLOAT", operation="GREATER_THAN")
    b.link(eddy, has_eddies.inputs["A"])
    has_eddies.inputs["B"].default_value = 0.0
    turbulence = switch(has_eddies.outputs["Result"], b.mul(0.3, b.mul(wave_a, wave_b)), 0.0)
    wind = b.scale(to_object(gi.outputs["Wind Direction"]),
                   b.mul(gi.outputs["Wind Strength"], b.add(gust, turbulence)))

    # growth: the strand at that fraction of its length (grow), its offsets in proportion.
    growth = b.maximum(gi.outputs["Growth"], 0.0)
    offset = b.vmath("ADD", b.vmath("ADD", b.scale(down, gi.outputs["Gravity"]), m), wind)
    offset = b.scale(offset, b.mul(b.mul(l3, length_scale), growth))
    grown = b.scale(direction, b.mul(full_height, b.sub(growth, 1.0)))

    # bound_offset: keep MIN_HEIGHT_FRACTION of the height above the root's tangent plane,
    # then cap the length at BEND_CAP * height.
    height = b.mul(full_height, growth)
    along = b.vmath("DOT_PRODUCT", offset, direction)
    min_along = b.mul(height, -(1.0 - MIN_HEIGHT_FRACTION))
    push = b.maximum(b.sub(min_along, along), 0.0)
    offset = b.vmath("ADD", offset, b.scale(direction, push))
    length = b.vmath("LENGTH", offset)
    cap = b.mul(height, BEND_CAP)
    offset = b.scale(offset, b.minimum(1.0, b.div(cap, b.maximum(length, 1e-20))))

    setpos = b.node("GeometryNodeSetPosition")
    b.link(gi.outputs["Geometry"], setpos.inputs["Geometry"])
    b.link(b.vmath("ADD", grown, offset), setpos.inputs["Offset"])
    # Growth 0: the shells would lie on the skin; delete every fur vertex above it.
    ungrown = b.node("FunctionNodeBooleanMath", operation="AND")
    b.link(b.node("FunctionNodeCompare", {"A": gi.outputs["Growth"], "B": 0.0}, data_type="FLOAT",
                  operation="LESS_EQUAL").outputs["Result"], ungrown.inputs[0])
    b.link(b.node("FunctionNodeCompare", {"A": l, "B": 0.0}, data_type="FLOAT",
                  operation="GREATER_THAN").outputs["Result"], ungrown.inputs[1])
    delete = b.node("GeometryNodeDeleteGeometry", domain="POINT")
    b.link(setpos.outputs[0], delete.inputs["Geometry"])
    b.link(ungrown.outputs[0], delete.inputs["Selection"])
    b.link(delete.outputs[0], go.inputs["Geometry"])
    return group


def socket_id(group, name):
    for item in group.interface.items_tree:
        if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.name == name:
            return item.identifier
    raise KeyError(name)


def add_modifier(obj, info, length=None):
    """Adds (or finds) the motion modifier, last in the stack (after an Armature), with the
    file's shader_defaults. `length` is the fur's length in the mesh's units (version 2
    records it per primitive; the file's `length` and `gravity_force` are in scene units, so
    gravity is scaled by the same ratio; velocity is turned into object space by the node)."""
    length = info.length if length is None else length
    ratio = length / info.length if info.length > 0.0 else 1.0
    mod = obj.modifiers.get(MODIFIER_NAME)
    if mod is None:
        mod = obj.modifiers.new(MODIFIER_NAME, "NODES")
    group = motion_group()
    mod.node_group = group
    values = {
        "Gravity": info["gravity_force"] * ratio,
        "Movement Scale": info["movement_scale"],
        "Movement Flip": tuple(info["movement_flip"]),
        "Fur Length": length,
        "Wind Direction": blender_axes(info["wind_direction"]),
        "Wind Strength": info["wind_strength"] * ratio,
        "Wind Gust Hz": info["wind_gust_hz"],
        "Wind Turbulence Scale": info["wind_turbulence_scale"],
        "Growth": info["growth"],
    }
    for name, value in values.items():
        mod[socket_id(group, name)] = value
    return mod


def set_input(obj, name, value):
    mod = obj.modifiers[MODIFIER_NAME]
    mod[socket_id(mod.node_group, name)] = value
    obj.update_tag()


def get_input(obj, name):
    mod = obj.modifiers[MODIFIER_NAME]
    return mod[socket_id(mod.node_group, name)]


class Spring:
    """crates/furbake-technique/src/spring.rs SpringDamper: value follows a target velocity.
    The value is an array of any shape (a velocity; every joint's rate columns at once), each
    number its own spring."""

    def __init__(self, value):
        w = 2.0 * math.pi * technique.SPRING_HZ
        self.k = w * w
        self.c = 2.0 * technique.SPRING_DAMPING_RATIO * w
        self.value = np.array(value, dtype=np.float64)
        self.rate = np.zeros_like(self.value)

    def step(self, target, dt):
        # As spring.rs: a non-finite or non-positive dt, or a non-finite target, is ignored.
        target = np.asarray(target, dtype=np.float64)
        if not (math.isfinite(dt) and dt > 0.0) or not np.all(np.isfinite(target)):
            return
        n = min(max(1, math.ceil(dt / technique.SPRING_MAX_SUBSTEP)), technique.SPRING_MAX_SUBSTEPS)
        h = min(dt / n, technique.SPRING_MAX_SUBSTEP)
        for _ in range(n):
            self._implicit_step(target, h)
        rest = dt - h * n
        if rest > 0.0:
            self._implicit_step(target, rest)

    def _implicit_step(self, target, h):
        self.rate = (self.rate + h * self.k * (target - self.value)) / (1.0 + h * self.c + h * h * self.k)
        self.value = self.value + h * self.rate


def bake_velocity(scene, obj):
    """Keyframes the modifier's Velocity from the object's world motion, frame to frame, over
    the scene's frame range. Returns the largest speed (0: the object does not move, and any
    earlier keyframes are removed)."""
    mod = obj.modifiers[MODIFIER_NAME]
    ident = socket_id(mod.node_group, "Velocity")
    path = 'modifiers["%s"]["%s"]' % (mod.name, ident)
    if not transform_may_move(obj):
        # Nothing moves the object: skip the (slow) walk over every frame.
        remove_fcurves(obj, lambda p: p == path)
        mod[ident] = (0.0, 0.0, 0.0)
        return 0.0
    fps = scene.render.fps / scene.render.fps_base
    dt = 1.0 / fps
    start, end = scene.frame_start, scene.frame_end
    keep = scene.frame_current
    positions = []
    for f in range(start - 1, end + 1):
        scene.frame_set(f)
        positions.append(obj.matrix_world.translation.copy())
    scene.frame_set(keep)
    raw = [(positions[i + 1] - positions[i]) * fps for i in range(len(positions) - 1)]
    remove_fcurves(obj, lambda p: p == path)
    top = max((float(np.linalg.norm(v)) for v in raw), default=0.0)
    if top == 0.0:
        mod[ident] = (0.0, 0.0, 0.0)
        return 0.0
    spring = Spring(raw[0])
    for i, v in enumerate(raw):
        if i > 0:
            spring.step(v, dt)
        mod[ident] = [float(x) for x in spring.value]
        obj.keyframe_insert(data_path=path, frame=start + i)
    for fcurve in _fcurves(obj, path):
        for k in fcurve.keyframe_points:
            k.interpolation = "LINEAR"
    return top


TRANSFORM_PATHS = ("location", "rotation_euler", "rotation_quaternion", "rotation_axis_angle",
                   "scale", "delta_location", "delta_rotation_euler", "delta_rotation_quaternion",
                   "delta_scale")


def transform_may_move(obj):
    """Whether anything can move the object's world transform over time: an animated or
    driven transform, a constraint, or a parent bone / vertex, on it or any parent."""
    while obj is not None:
        if obj.constraints or obj.parent_type not in ("OBJECT",):
            return True
        ad = obj.animation_data
        if ad is not None:
            if any(d.data_path.startswith(TRANSFORM_PATHS) for d in ad.drivers):
                return True
            actions = [ad.action] + [s.action for t in ad.nla_tracks for s in t.strips]
            if any(fc.data_path.startswith(TRANSFORM_PATHS)
                   for action in actions for bag in _channelbags(action) for fc in bag.fcurves):
                return True
        obj = obj.parent
    return False


def _channelbags(action):
    """The action's F-curve containers: Blender 5 keeps F-curves in channelbags (layered
    actions); none for no action."""
    if action is None:
        return
    for layer in getattr(action, "layers", []):
        for strip in layer.strips:
            yield from strip.channelbags


def _action(obj):
    return obj.animation_data.action if obj.animation_data is not None else None


def _fcurves(obj, path):
    return [fc for bag in _channelbags(_action(obj)) for fc in bag.fcurves if fc.data_path == path]


def remove_fcurves(obj, matches):
    """Removes the object's F-curves whose data path `matches` (a predicate)."""
    for bag in _channelbags(_action(obj)):
        for fc in [fc for fc in bag.fcurves if matches(fc.data_path)]:
            bag.fcurves.remove(fc)
