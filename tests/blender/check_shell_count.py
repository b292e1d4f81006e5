"""The look at two shell counts in Cycles (tests/blender_port.rs
`cycles_looks_at_16_shells_as_at_128`): each file imported through the add-on and rendered whole,
front view (the preview rig at azimuth 0, elevation 0, its opaque clear colour), with its fur and
with its skin alone (growth 0); a strands file whose shells integrate sub-slabs also with every
sub-slab read at the fragment's own texel (the control: the add-on before its column followed the
view ray). The Rust test measures the looks from the pictures.

usage: check_shell_count.py SIZE SAMPLES OUT_DIR GLB...
Writes OUT_DIR/<stem>_fur.png, <stem>_skin.png (and <stem>_one_texel.png); reports per stem
whether the material reads its sub-slabs along the view ray."""

import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import scene  # noqa: E402
from scene import fur_material, motion, np  # noqa: E402
from furbake_blender import format as fmt  # noqa: E402

size, samples, out = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
started = time.time()
facts = {}


def group_node(obj):
    for slot in obj.material_slots:
        m = slot.material
        if m is not None and m.get("furbake_material"):
            return m.node_tree, next(n for n in m.node_tree.nodes if n.bl_idname == "ShaderNodeGroup")
    raise AssertionError("no furbake fur material on %s" % obj.name)


for glb in sys.argv[4:]:
    stem = os.path.splitext(os.path.basename(glb))[0]
    scene.fresh()
    furs = scene.import_fur(glb)
    scene.viewer_camera_and_light(furs, azimuth=0.0, elevation=0.0)
    scene.cycles(size, samples, transparent=False)
    tree, group = group_node(furs[0])
    sub_slabs = [s for s in group.inputs if s.name.startswith("Noise ") and s.name[6:].isdigit()]
    own = group.inputs["Noise"].links[0].from_node
    # Along the view ray: every sub-slab's texel from its own texture read, at a moved UV.
    ray = bool(sub_slabs) and all(
        s.is_linked and s.links[0].from_node != own
        and s.links[0].from_node.inputs["Vector"].is_linked for s in sub_slabs)
    names = {a.name for a in furs[0].data.attributes}
    # The column's strand is as grown: the drift reads the object's own Growth.
    growth = [n for n in tree.nodes if n.bl_idname == "ShaderNodeAttribute"
              and n.attribute_type == "OBJECT" and n.attribute_name == fur_material.growth_path()]
    if growth:
        motion.set_input(furs[0], "Growth", 0.75)
        facts[stem + "_growth_read"] = furs[0].path_resolve(growth[0].attribute_name)
        motion.set_input(furs[0], "Growth", 1.0)
    facts[stem] = {
        "sub_slabs": len(sub_slabs) + 1,
        "view_ray": ray,
        "drift_attributes": all(n in names for n in (fur_material.DP_DU, fur_material.DP_DV,
                                                      fur_material.STRAND)),
    }
    if facts[stem]["drift_attributes"]:
        # The demo sphere's strands stand along its normal, the fur's length long (a strand in
        # the file's glTF axes, not Blender's, would not).
        mesh = furs[0].data
        strand = np.empty(len(mesh.loops) * 3)
        mesh.attributes[fur_material.STRAND].data.foreach_get("vector", strand)
        strand = strand.reshape(-1, 3)
        corner_vertex = np.empty(len(mesh.loops), dtype=np.int64)
        mesh.loops.foreach_get("vertex_index", corner_vertex)
        normal = np.empty(len(mesh.vertices) * 3)
        mesh.vertices.foreach_get("normal", normal)
        normal = normal.reshape(-1, 3)[corner_vertex]
        length = np.linalg.norm(strand, axis=1)
        on = length > 0.0
        facts[stem]["strand_cos_normal"] = float(
            ((strand[on] / length[on, None]) * normal[on]).sum(axis=1).min())
        facts[stem]["strand_length"] = [float(length[on].min()), float(length[on].max())]
        # The UV frame points where Blender's own tangents (MikkTSpace, averaged over each
        # vertex's triangles) say u and v grow: the 5th percentile of the cosines.
        mesh.calc_tangents(uvmap=fmt.UV_MAIN)
        tangent = np.empty(len(mesh.loops) * 3)
        bitangent = np.empty(len(mesh.loops) * 3)
        mesh.loops.foreach_get("tangent", tangent)
        mesh.loops.foreach_get("bitangent", bitangent)
        for name, want in ((fur_material.DP_DU, tangent), (fur_material.DP_DV, bitangent)):
            got = np.empty(len(mesh.loops) * 3)
            mesh.attributes[name].data.foreach_get("vector", got)
            got, want = got.reshape(-1, 3)[on], want.reshape(-1, 3)[on]
            cos = (got * want).sum(axis=1) / np.maximum(
                np.linalg.norm(got, axis=1) * np.linalg.norm(want, axis=1), 1e-20)
            facts[stem][name + "_cos_mikktspace"] = float(np.percentile(cos, 5))
        mesh.free_tangents()
    scene.render(os.path.join(out, stem + "_fur.png"))
    if sub_slabs:
        # The control: every sub-slab at the fragment's texel.
        for s in sub_slabs:
            alpha = group.inputs["Noise Alpha " + s.name[6:]]
            tree.links.new(own.outputs["Color"], s)
            tree.links.new(own.outputs["Alpha"], alpha)
        scene.render(os.path.join(out, stem + "_one_texel.png"))
    for obj in furs:
        motion.set_input(obj, "Growth", 0.0)
    scene.render(os.path.join(out, stem + "_skin.png"))

facts["seconds"] = time.time() - started
scene.report(**facts)
