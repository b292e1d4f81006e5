"""The shared Fox's Walk: the add-on's per-joint lag against our viewer's maths.

usage: check_joint_lag.py FOX_FUR_GLB VIEWER_JSON. VIEWER_JSON (written by
tests/blender_port.rs from furbake_viewer's `SkinMotion`): the time into the clip, the lag unit
(the bounding radius) and, per joint (node name), the viewer's skinning matrix and its
spring-filtered lag matrix (column-major 4 x 4, glTF's axes, per radius).

The viewer's expectation is re-derived here from that and from the file's own data (the bind
positions, `_FUR`, the layers and the skin weights as imported), independent of Blender's
armature: velocity = sum_i w_i lag_i (root, 1); offset = -velocity * movement_scale * l^3 * length
factor.
Blender's is the evaluated mesh with the joint lag on less the same with it off (gravity 0, so
nothing else moves the fur), on the fur vertices the displacement bound leaves alone."""

import json
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene  # noqa: E402
from scene import bpy, motion, np  # noqa: E402

glb, viewer_json = sys.argv[1], sys.argv[2]
viewer = json.load(open(viewer_json))
facts = {}
started = time.time()

scene.fresh()
obj = scene.import_fur(glb)[0]
sc = bpy.context.scene
# The import already keyed a joint lag (from whatever the importer plays).
kinds = [m.name for m in obj.modifiers]
facts["modifiers"] = kinds
assert kinds.index(motion.JOINT_MODIFIER_NAME) == kinds.index(motion.MODIFIER_NAME) - 1, kinds
assert kinds.index("Armature") < kinds.index(motion.JOINT_MODIFIER_NAME), kinds
joint_mod = obj.modifiers[motion.JOINT_MODIFIER_NAME]
imported_keys = [fc for layer in obj.animation_data.action.layers for strip in layer.strips
                 for bag in strip.channelbags for fc in bag.fcurves
                 if fc.data_path.startswith('modifiers["%s"]' % joint_mod.name)]
facts["import_keyed_fcurves"] = len(imported_keys)
# The joints that move in what the importer plays are keyed (a still column is set, not keyed).
assert 3 * 4 <= len(imported_keys) <= 3 * 4 * len(viewer["joints"]), facts

# The viewer plays the clip from its start with the springs at rest: here the same clip as the
# scene's range, from its first frame, and the operator keys the lag again.
arm = scene.play(obj, bpy.data.actions[viewer["animation"]])
fps = sc.render.fps / sc.render.fps_base
facts["clip_frames"] = [sc.frame_start, sc.frame_end]
assert abs((sc.frame_end - sc.frame_start) / fps - viewer["duration"]) < 1e-3, (facts, viewer["duration"])
unit = joint_mod[motion.socket_id(joint_mod.node_group, "Lag Unit")]
facts["lag_unit"] = [float(unit), viewer["lag_unit"]]
assert abs(unit / viewer["lag_unit"] - 1.0) < 1e-4, facts

motion.set_input(obj, "Gravity", 0.0)
assert motion.get_input(obj, "Wind Strength") == 0.0
frame = sc.frame_start + viewer["time"] * fps
sc.frame_set(int(frame), subframe=frame - int(frame))

# glTF's axes to Blender's (x, -z, y), as the importer converts the file (no object transform:
# the Fox's mesh and armature objects are at the identity).
C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
for placed in (obj, arm):
    assert np.allclose(np.array(placed.matrix_world), np.eye(4)), placed.name


def to_blender(m):
    """A glTF-space 4 x 4 (column-major list) as it acts in Blender's axes: C m C^-1."""
    m = np.array(m, dtype=np.float64).reshape(4, 4).T
    out = np.zeros((4, 4))
    out[:3, :3] = C @ m[:3, :3] @ C.T
    out[:3, 3] = C @ m[:3, 3]
    out[3, 3] = m[3, 3]
    return out


# Blender plays the pose the viewer does: each bone's deformation is the joint's skinning matrix.
pose_error = 0.0
for j in viewer["joints"]:
    pb = arm.pose.bones[j["name"]]
    d = np.array(pb.matrix @ pb.bone.matrix_local.inverted())
    s = to_blender(j["skin"])
    pose_error = max(pose_error, float(np.abs(d[:3, :3] - s[:3, :3]).max()),
                     float(np.abs(d[:3, 3] - s[:3, 3]).max() / unit))
facts["pose_error"] = pose_error
assert pose_error < 1e-3, facts

# The file's data: bind positions, fur directions, layers, weights per joint.
mesh = obj.data
n = len(mesh.vertices)
rest = np.empty(n * 3)
mesh.vertices.foreach_get("co", rest)
rest = rest.reshape(n, 3)
layer = scene.layer_values(mesh).astype(np.float64)
direction = scene.fur_directions(mesh).astype(np.float64) @ C.T
names = [j["name"] for j in viewer["joints"]]
index = {g.name: g.index for g in obj.vertex_groups}
assert all(name in index for name in names), (names, list(index))
weights = np.zeros((n, len(names)))
column = {index[name]: k for k, name in enumerate(names)}
for v in mesh.vertices:
    for g in v.groups:
        if g.group in column:
            weights[v.index, column[g.group]] = g.weight
fur_length = motion.get_input(obj, "Fur Length")
movement_scale = motion.get_input(obj, "Movement Scale")
assert tuple(motion.get_input(obj, "Movement Flip")) == (1.0, 1.0, 1.0)
# The length factor (TEXCOORD_2.x: the concave shortening; no masks here): a shorter strand
# lags in proportion, from a root nearer its shell.
uv2 = np.empty(len(mesh.loops) * 2)
mesh.uv_layers["UVMap.002"].data.foreach_get("uv", uv2)
corner = np.empty(len(mesh.loops), dtype=np.int64)
mesh.loops.foreach_get("vertex_index", corner)
length_factor = np.ones(n)
length_factor[corner] = uv2.reshape(-1, 2)[:, 0]
fur = np.nonzero(layer > 0.0)[0]

height = fur_length * layer * length_factor
root = rest - direction * height[:, None]
lags = np.array([to_blender(j["lag"]) for j in viewer["joints"]])  # (joints, 4, 4)
root_h = np.concatenate([root, np.ones((n, 1))], axis=1)
velocity = np.einsum("vj,jab,vb->va", weights, lags, root_h)[:, :3]
expected = -velocity * movement_scale * (layer ** 3 * length_factor)[:, None]


def displaced():
    p, _ = scene.evaluated_points(obj)
    return p


with_lag = displaced()
joint_mod.show_viewport = False
without = displaced()
joint_mod.show_viewport = True
blender = with_lag - without

# Where the bound leaves the offset alone (|o| < 0.7 H: above the tangent plane's floor and
# under the bend cap), on the legs (the feet's and legs' bones lead) and on the body.
lead = np.array(names)[np.argmax(weights, axis=1)]
legs = np.array(["Leg" in x or "Foot" in x for x in lead])
body = np.array(["Spine" in x or "Hip" in x for x in lead])
free = np.zeros(n, dtype=bool)
free[fur] = np.linalg.norm(expected[fur], axis=1) < 0.7 * height[fur]
facts["compared"] = {"legs": int((free & legs).sum()), "body": int((free & body).sum()),
                     "fur": int(len(fur))}
assert (free & legs).sum() > 2000 and (free & body).sum() > 2000, facts


def miss(got, where):
    """Summed error over summed expected offset, where."""
    return float(np.linalg.norm(got[where] - expected[where], axis=1).sum()
                 / np.linalg.norm(expected[where], axis=1).sum())


facts["offset_mean"] = {"legs": float(np.linalg.norm(expected[free & legs], axis=1).mean()),
                        "body": float(np.linalg.norm(expected[free & body], axis=1).mean()),
                        "fur_length": float(fur_length)}
facts["miss"] = {"legs": miss(blender, free & legs), "body": miss(blender, free & body)}
worst = np.linalg.norm(blender[free] - expected[free], axis=1).max()
facts["worst_over_fur_length"] = float(worst / fur_length)
TOLERANCE = 0.01
assert facts["miss"]["legs"] < TOLERANCE and facts["miss"]["body"] < TOLERANCE, facts
assert worst < 0.01 * fur_length, facts

# Controls, which must miss the viewer on the legs: the joint lag off (the object-level path
# alone: the Fox's object does not move), and the single offset for every vertex that comes
# closest (the most any object-level lag can do: one velocity for the whole object).
everywhere = free & (legs | body)
scale = -movement_scale * layer ** 3 * length_factor
best = (expected[everywhere] / scale[everywhere, None]).mean(axis=0)
uniform = scale[:, None] * best[None, :]
facts["control_miss_legs"] = {"off": miss(np.zeros_like(blender), free & legs),
                              "one_velocity": miss(uniform, free & legs)}
assert min(facts["control_miss_legs"].values()) > 10 * TOLERANCE, facts

# What a user sees: a swinging leg's fur lags against that leg's own motion (its roots' velocity
# now, from the skin's positions a moment apart), and the two hind legs' fur lags in different
# directions (they swing in opposite phases), where one object velocity moves all alike.
h = 1.0 / 240.0
sc.frame_set(int(frame - h * fps), subframe=(frame - h * fps) - int(frame - h * fps))
joint_mod.show_viewport = False
before = displaced()
joint_mod.show_viewport = True
sc.frame_set(int(frame), subframe=frame - int(frame))
skin_velocity = (without - before) / h
per_leg = {}
for side in ("Left", "Right"):
    leg = free & np.array(["%sLeg" % side in x or "%sFoot" % side in x for x in lead]) & (layer > 0.5)
    v = skin_velocity[leg]
    o = blender[leg]
    against = (np.sum(v * o, axis=1) < 0.0).mean()
    per_leg[side] = {"vertices": int(leg.sum()), "against_motion": float(against),
                     "mean_offset": [float(x) for x in o.mean(axis=0)]}
facts["hind_legs"] = per_leg
for side, leg in per_leg.items():
    assert leg["vertices"] > 200 and leg["against_motion"] > 0.8, facts
a, b = (np.array(per_leg[s]["mean_offset"]) for s in ("Left", "Right"))
facts["hind_legs_offset_cos"] = float(a @ b / (np.linalg.norm(a) * np.linalg.norm(b)))
assert facts["hind_legs_offset_cos"] < 0.0, facts

# The rig placed elsewhere in the world (the armature object turned and moved): the lag, keyed
# again, turns with it (each bone's deformation is taken in the mesh object's space).
from mathutils import Matrix  # noqa: E402

turn = Matrix.Translation((30.0, -20.0, 5.0)) @ Matrix.Rotation(np.radians(70.0), 4, (0.3, 0.2, 1.0))
arm.matrix_world = turn
bpy.context.view_layer.update()
with bpy.context.temp_override(object=obj, active_object=obj):
    assert bpy.ops.object.furbake_bake_motion() == {"FINISHED"}
sc.frame_set(int(frame), subframe=frame - int(frame))
turned_with = displaced()
joint_mod.show_viewport = False
turned = turned_with - displaced()
joint_mod.show_viewport = True
rotation = np.array(turn)[:3, :3]
facts["turned_rig_miss"] = miss(turned @ rotation, free & (legs | body))
assert facts["turned_rig_miss"] < TOLERANCE, facts

facts["seconds"] = time.time() - started
scene.report(**facts)
