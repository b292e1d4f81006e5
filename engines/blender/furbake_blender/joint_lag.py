"""The fur's lag per joint, as the viewer's (crates/furbake-viewer/src/skeleton.rs `SkinMotion`).

A skinned vertex's velocity is `sum_i w_i * dD_i/dt * p`: `D_i` a bone's deformation matrix
(what the Armature modifier applies, in the mesh object's space), `p` the strand root's rest
position, `w_i` the vertex's vertex-group weights. Skinning is linear in the matrices and the
spring-damper is a linear filter, so `bake` filters each bone's `dD_i/dt` (12 numbers: the xyz
of its four columns; the difference of poses one `SPRING_FRAME` apart, sampled at that step from
the scene's first frame, where the springs start at rest) and keys the filtered columns into
the `furbake joint lag` modifier. Its group (one per object, unrolled over the object's joints)
blends them per vertex by the vertex groups' weights, divides by the bounding radius in scene
units (the viewer's `lag_unit`, the modifier's *Lag Unit*) and writes the four columns as point
attributes (`motion.LAG_COLUMNS`), which the `furbake motion` group applies to the root's rest
position and adds to the object's velocity: legs and tail lag on their own.
"""

import math

import bpy
import numpy as np

from . import motion, technique
from .nodes import NodeBuilder, group_socket, modifier_group

# Bumped when the group's nodes change: an older group is rebuilt.
GROUP_VERSION = 1
# Below this summed weight the Armature modifier leaves a vertex where it is (armature.cc).
MIN_CONTRIBUTION = 1e-4


def skin_of(obj):
    """(armature object, [names of the vertex groups its deforming bones move]) for an object
    an Armature modifier deforms through vertex groups; None otherwise (unskinned, or skinned by
    envelopes, which have no per-vertex weights to blend)."""
    if obj is None or obj.type != "MESH":
        return None
    for mod in obj.modifiers:
        arm = getattr(mod, "object", None)
        if mod.type == "ARMATURE" and arm is not None and arm.type == "ARMATURE" and mod.use_vertex_groups:
            deform = {b.name for b in arm.data.bones if b.use_deform}
            names = [g.name for g in obj.vertex_groups if g.name in deform]
            if names:
                return arm, names
    return None


def lag_unit(objects):
    """Half the diagonal of the world bounds of the objects' meshes as they lie undeformed (the
    bind pose): the viewer's `bounding_radius` of the file's rest pose, in scene units. Meshes
    that only draw bones (custom bone shapes) are not the file's."""
    shapes = {pb.custom_shape for o in objects if o.type == "ARMATURE" for pb in o.pose.bones}
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for o in objects:
        if o.type != "MESH" or o in shapes or not len(o.data.vertices):
            continue
        co = np.empty(len(o.data.vertices) * 3)
        o.data.vertices.foreach_get("co", co)
        m = np.array(o.matrix_world)
        world = co.reshape(-1, 3) @ m[:3, :3].T + m[:3, 3]
        lo, hi = np.minimum(lo, world.min(axis=0)), np.maximum(hi, world.max(axis=0))
    radius = 0.5 * float(np.linalg.norm(hi - lo)) if np.all(np.isfinite(lo)) else 0.0
    return radius if radius > 0.0 else 1.0


def _group_name(obj):
    return (motion.JOINT_GROUP_PREFIX + obj.name)[:63]


def joint_group(obj, joints):
    """The object's joint-lag group: a panel of four rate columns per joint, blended by the
    joints' vertex groups into the `motion.LAG_COLUMNS` attributes."""
    key = "\n".join(joints)
    # Other joints (the vertex groups changed) or an older add-on: rebuilt.
    group, build = modifier_group(
        _group_name(obj),
        lambda g: g.get("furbake_joints") == key and g.get("furbake_version", 0) >= GROUP_VERSION)
    if not build:
        return group
    group["furbake_joints"] = key
    group["furbake_version"] = GROUP_VERSION
    unit = group_socket(group, "Lag Unit", "INPUT", "NodeSocketFloat", 1.0,
                        description="the file's bounding radius in scene units: the joint lag's "
                                    "velocity is in radii per second, as the viewer's")
    unit.min_value = 1e-6
    for joint in joints:
        panel = group.interface.new_panel(joint, default_closed=True)
        for column in motion.COLUMN_INPUTS:
            s = group.interface.new_socket(column, in_out="INPUT", socket_type="NodeSocketVector",
                                           parent=panel)
            s.description = ("the bone's spring-filtered rate of change of its deformation matrix, "
                             "this column (object space, per second); keyed by 'Update fur lag "
                             "from animation'")

    b = NodeBuilder(group)
    gi = b.node("NodeGroupInput")
    go = b.node("NodeGroupOutput")
    # The group input's outputs follow the interface: Geometry, Lag Unit, then each panel's.
    first = 2
    columns = [None] * 4
    total = None
    for j, joint in enumerate(joints):
        w = b.node("GeometryNodeInputNamedAttribute", data_type="FLOAT")
        w.inputs["Name"].default_value = joint
        w = w.outputs["Attribute"]
        for c in range(4):
            term = b.scale(gi.outputs[first + 4 * j + c], w)
            columns[c] = term if columns[c] is None else b.vmath("ADD", columns[c], term)
        total = w if total is None else b.add(total, w)
    # As the Armature modifier: the weights normalised by their sum, no motion below
    # MIN_CONTRIBUTION; then per bounding radius.
    moved = b.node("FunctionNodeCompare", data_type="FLOAT", operation="GREATER_THAN")
    b.link(total, moved.inputs["A"])
    moved.inputs["B"].default_value = MIN_CONTRIBUTION
    factor = b.node("GeometryNodeSwitch", input_type="FLOAT")
    b.link(moved.outputs["Result"], factor.inputs["Switch"])
    factor.inputs["False"].default_value = 0.0
    b.link(b.div(1.0, b.mul(b.maximum(total, MIN_CONTRIBUTION), b.maximum(gi.outputs["Lag Unit"], 1e-6))),
           factor.inputs["True"])
    geometry = gi.outputs["Geometry"]
    for name, column in zip(motion.LAG_COLUMNS, columns):
        store = b.node("GeometryNodeStoreNamedAttribute", data_type="FLOAT_VECTOR", domain="POINT")
        b.link(geometry, store.inputs["Geometry"])
        store.inputs["Name"].default_value = name
        b.link(b.scale(column, factor.outputs[0]), store.inputs["Value"])
        geometry = store.outputs["Geometry"]
    b.link(geometry, go.inputs["Geometry"])
    return group


def column_ids(group):
    """{(joint, column index): socket identifier} of a joint-lag group."""
    ids = {}
    for item in group.interface.items_tree:
        if item.item_type == "SOCKET" and item.in_out == "INPUT" and item.parent is not None \
                and item.name in motion.COLUMN_INPUTS:
            ids[(item.parent.name, motion.COLUMN_INPUTS.index(item.name))] = item.identifier
    return ids


def add_modifier(obj, unit):
    """Adds (or updates) the joint-lag modifier of a skinned object, between its Armature
    modifier and the motion modifier (which reads its attributes), with `unit` as its Lag Unit;
    turns on Blender's `rest_position` attribute, the roots' rest positions. Returns the
    modifier, or None (and removes an old one) when the object is not skinned through vertex
    groups."""
    skin = skin_of(obj)
    mod = obj.modifiers.get(motion.JOINT_MODIFIER_NAME)
    if skin is None:
        if mod is not None:
            obj.modifiers.remove(mod)
        return None
    obj.add_rest_position_attribute = True
    if mod is None:
        mod = obj.modifiers.new(motion.JOINT_MODIFIER_NAME, "NODES")
    mod.node_group = joint_group(obj, skin[1])
    names = [m.name for m in obj.modifiers]
    if motion.MODIFIER_NAME in names and names.index(mod.name) > names.index(motion.MODIFIER_NAME):
        obj.modifiers.move(names.index(mod.name), names.index(motion.MODIFIER_NAME))
    mod[motion.socket_id(mod.node_group, "Lag Unit")] = float(unit)
    return mod


def pose_may_move(arm, obj):
    """Whether anything can change the deformation over time: the armature's animation (an
    action, NLA strips or drivers), a bone constraint, or a moving transform of the armature or
    the object (which the deformation in the object's space depends on)."""
    ad = arm.animation_data
    if ad is not None and (ad.action is not None or len(ad.nla_tracks) or len(ad.drivers)):
        return True
    if any(len(pb.constraints) for pb in arm.pose.bones):
        return True
    return motion.transform_may_move(arm) or motion.transform_may_move(obj)


def _deformations(arm, obj, joints):
    """Every joint's deformation matrix now, in the object's space (as the Armature modifier:
    armature space conjugated by the object-to-armature transform): shape (joints, 4, 4)."""
    premat = arm.matrix_world.inverted() @ obj.matrix_world
    post = premat.inverted()
    bones = arm.pose.bones
    return np.array([post @ bones[j].matrix @ bones[j].bone.matrix_local.inverted() @ premat
                     for j in joints])


def sample_rates(scene, obj, arm, joints):
    """(frames, rates): the scene frames one SPRING_FRAME apart from the first, and each joint's
    dD/dt there, shape (samples, joints, 4 columns, 3): backward differences, forward at the
    first frame (the viewer's `rates`). The scene's frame range is the clip; its end is its loop
    point, never differenced across. The object's own modifiers are off while sampling (only
    the bones are read)."""
    fps = scene.render.fps / scene.render.fps_base
    h = technique.SPRING_FRAME
    start = scene.frame_start
    count = max(int(math.floor((scene.frame_end - start) / fps / h + 1e-6)) + 1, 1)
    frames = [start + k * h * fps for k in range(max(count, 2))]
    keep = (scene.frame_current, scene.frame_subframe)
    shown = [(m, m.show_viewport) for m in obj.modifiers]
    poses = []
    try:
        for m, _ in shown:
            m.show_viewport = False
        for f in frames:
            whole = math.floor(f)
            scene.frame_set(int(whole), subframe=f - whole)
            poses.append(_deformations(arm, obj, joints))
    finally:
        for m, on in shown:
            m.show_viewport = on
        scene.frame_set(keep[0], subframe=keep[1])
    poses = np.array(poses)
    rates = (poses[1:] - poses[:-1]) / h
    rates = np.concatenate([rates[:1], rates])[:count]
    # Columns' xyz: (samples, joints, 4, 3).
    return frames[:count], np.transpose(rates[:, :, :3, :], (0, 1, 3, 2))


def bake(scene, obj):
    """Keys the joint-lag modifier's rate columns over the scene's frame range, spring-filtered
    from rest at its first frame, one key per SPRING_FRAME (a column that does not change is set,
    not keyed). Returns (joints, keys), 0 keys when no bone moves, or None when the object has
    no joint-lag modifier."""
    mod = obj.modifiers.get(motion.JOINT_MODIFIER_NAME)
    skin = skin_of(obj)
    if mod is None or skin is None:
        return None
    arm, joints = skin
    group = joint_group(obj, joints)
    mod.node_group = group
    ids = column_ids(group)
    prefix = 'modifiers["%s"]' % mod.name
    motion.remove_fcurves(obj, lambda p: p.startswith(prefix))
    if not pose_may_move(arm, obj):
        # Nothing animates the bones: no lag, and no (slow) walk over every frame.
        for key in ids.values():
            mod[key] = [0.0, 0.0, 0.0]
        obj.update_tag()
        return len(joints), 0
    frames, rates = sample_rates(scene, obj, arm, joints)
    spring = motion.Spring(rates[0])
    values = [spring.value.copy()]
    for r in rates[1:]:
        spring.step(r, technique.SPRING_FRAME)
        values.append(spring.value.copy())
    values = np.array(values)  # (keys, joints, 4, 3)
    for j, joint in enumerate(joints):
        for c in range(4):
            mod[ids[(joint, c)]] = [float(x) for x in values[0, j, c]]
    if not np.any(values):
        obj.update_tag()
        return len(joints), 0
    ad = obj.animation_data or obj.animation_data_create()
    if ad.action is None:
        ad.action = bpy.data.actions.new("%s furbake lag" % obj.name)
    co = np.empty((len(frames), 2))
    co[:, 0] = frames
    for j, joint in enumerate(joints):
        for c in range(4):
            path = '%s["%s"]' % (prefix, ids[(joint, c)])
            for axis in range(3):
                if np.all(values[:, j, c, axis] == values[0, j, c, axis]):
                    continue  # constant (a bone that does not move): the value set above
                fc = ad.action.fcurve_ensure_for_datablock(obj, path, index=axis,
                                                           group_name=motion.JOINT_MODIFIER_NAME)
                co[:, 1] = values[:, j, c, axis]
                fc.keyframe_points.add(len(frames))
                fc.keyframe_points.foreach_set("co", co.ravel())
                fc.keyframe_points.foreach_set("interpolation", [1] * len(frames))  # LINEAR
                fc.update()
    obj.update_tag()
    return len(joints), len(frames)

