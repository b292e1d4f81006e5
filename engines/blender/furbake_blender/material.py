"""The fur's node material: FORMAT.md's technique in Cycles and EEVEE.

`furbake fur` (a shader node group, shared by every fur material) computes, per shading
point, the same terms as crates/furbake-technique/src/fur_functions.wgsl:
- alpha: `alpha_fit(n, l, d)` for `classic` noise, `strand_alpha(h, dist, l, d)` for `strands`
  (dist = 1 - A / h), which a shell tests at its slab's floor `slab_floor(l, N)`; a shell
  then has its slab's opacity `slab_alpha(alpha, reference_shells, N)` (FORMAT.md "Shell
  opacity"); fins keep alpha and l and are weighted by `fin_weight`; back faces are
  transparent (the viewer culls them);
- albedo: `root_shadow(base * tint, shadow_colour, l', shadow_range)`, tint = 0.8 + 0.4 h for
  strands, l' the slab's centre `slab_centre(l, N)` for strands shells (l otherwise). The
  layer occlusion `lerp(shadow_colour, 1, occlusion(l') * shadow_range)` is the viewer's
  factor on the *ambient* only (`shade_fur`); a Cycles BSDF cannot tell the sun from the world,
  so on the albedo it would darken the sun's light too (to 0.35 at mid layers: the add-on's
  fur rendered at 0.4x the viewer's luminance). The group's Occlusion input weights it, 0 by
  default.
- the column: below `reference_shells` a strands shell integrates its slab in sub-slabs, and
  sub-slab j reads the noise at `uv + drift * j / (m N)`, where the view ray crosses the finer
  stack's shell j (`slab_drift`; docs/technique.md "A shell stands for its slab"). A node tree
  has no screen-space derivatives, so the UV's frame in the surface comes from the mesh: the
  importer stores each triangle's dP/du, dP/dv and the strand vector as corner attributes
  (`add_drift_attributes`), which `slab_drift` takes in place of the screen's (the same
  formula, with the UV for the screen: dUV/dx = (1, 0), dUV/dy = (0, 1)).
Each function with a CPU reference (furbake_technique::reference) is its own node group
(FUNCTIONS), which crates/furbake-technique/tests/conformance.rs evaluates against it.
Blender lights the result itself: a Principled BSDF (roughness, specular) whose diffuse
albedo is `albedo * (1 - specular_strength)` as the viewer's (`shade_fur` takes the specular
weight from the diffuse) and whose specular is tinted by the albedo (the viewer's highlight is
the fibre's colour), plus a Translucent BSDF weighted by `sss_intensity` for the
back-light, mixed with a Transparent BSDF by alpha.
"""

import math

import bpy
import numpy as np

from . import format as fmt
from . import motion, technique
from .nodes import NodeBuilder, group_socket

GROUP_NAME = "furbake fur"
# fur_functions.wgsl's soft edge of a strand's cross-section (strand radii) and the viewer's
# default fin weight exponent: the technique's constants (technique.py, generated).
STRAND_EDGE = technique.STRAND_EDGE
FIN_POWER = technique.DEFAULT_FIN_POWER
# The node shade_skin puts in front of a skin's Base Color.
ROOT_SHADOW_NODE = "furbake root shadow"


F, C, V = "NodeSocketFloat", "NodeSocketColor", "NodeSocketVector"

# The corner attributes `add_drift_attributes` stores and the fur material reads (object space):
# the triangle's dP/du and dP/dv in the fur UV (Blender's UV map, V flipped as the texture reads
# it), and the strand over its whole length (`_FUR * length * TEXCOORD_2.x`, FORMAT.md).
DP_DU = "furbake_dp_du"
DP_DV = "furbake_dp_dv"
STRAND = "furbake_strand"


def _alpha_fit(b, n, l, d):
    # saturate((n * 2 - (l * l + l * n * 5)) * d) * n
    inner = b.add(b.mul(l, l), b.mul(b.mul(l, n), 5.0))
    return b.mul(b.saturate(b.mul(b.sub(b.mul(n, 2.0), inner), d)), n)


def _strand_alpha(b, h, dist, l, d):
    # saturate((1 - l / h - dist / d) / STRAND_EDGE), 0 where h <= 0 (between strands: at the
    # slab floor 0 of a stack's first shell, dist = 1 alone would leave 1 - 1/d > 0 for d > 1).
    # Where l >= h it is <= 0, as strand_alpha's early return.
    reach = b.sub(1.0, b.div(l, b.maximum(h, 1e-4)))
    alpha = b.saturate(b.div(b.sub(reach, b.div(dist, b.maximum(d, 1e-4))), STRAND_EDGE))
    return b.mul(alpha, b.math("GREATER_THAN", h, 0.0))


def _slab_alpha(b, alpha, reference_shells, shells):
    # 1 - (1 - alpha)^(reference_shells / N): exactly alpha at N = reference_shells; an opaque
    # texel stays opaque (0^x = 0).
    return b.sub(1.0, b.power(b.sub(1.0, alpha), b.div(reference_shells, b.maximum(shells, 1e-6))))


def _slab_floor(b, l, shells):
    # max(l - 1/N, 0) = l - min(l, 1/N)
    return b.sub(l, b.minimum(l, b.div(1.0, b.maximum(shells, 1e-6))))


def _slab_centre(b, l, shells):
    # max(l - 0.5/N, 0) = l - min(l, 0.5/N)
    return b.sub(l, b.minimum(l, b.div(0.5, b.maximum(shells, 1e-6))))


def _root_shadow(b, base, shadow, l, rng):
    # lerp(shadow * base, base, l * range) = base * lerp(shadow, 1, l * range)
    return b.multiply_colour(base, b.mix_colour(b.mul(l, rng), shadow, (1.0, 1.0, 1.0)))


def _occlusion(b, l):
    # l^2.2 + 0.04
    return b.add(b.power(b.maximum(l, 0.0), 2.2), 0.04)


def _occluded_ambient(b, sh, shadow, l, rng):
    # lerp(shadow * sh, sh, occlusion(l) * range)
    occlusion = b.call(function_group("occlusion"), l)
    return b.multiply_colour(sh, b.mix_colour(b.mul(occlusion, rng), shadow, (1.0, 1.0, 1.0)))


def _slab_drift(b, v, n, strand, dp_dx, dp_dy, duv_dx, duv_dy):
    # The UV's gradients in the surface from two directions in it and the UV's change along
    # them (Schüler 2006), applied to w = strand - v (strand.n) / max(v.n, MIN_DRIFT_COS).
    dp_dy_perp = b.vmath("CROSS_PRODUCT", dp_dy, n)
    dp_dx_perp = b.vmath("CROSS_PRODUCT", n, dp_dx)
    det = b.vmath("DOT_PRODUCT", dp_dx, dp_dy_perp)
    # 1 / det, 0 where |det| < 1e-20 (no frame: no drift).
    inv = b.mul(b.div(1.0, det), b.sub(1.0, b.math("LESS_THAN", b.math("ABSOLUTE", det), 1e-20)))
    dx = b.node("ShaderNodeSeparateXYZ", {0: duv_dx}).outputs
    dy = b.node("ShaderNodeSeparateXYZ", {0: duv_dy}).outputs

    def grad(axis):
        g = b.vmath("ADD", b.scale(dp_dy_perp, dx[axis]), b.scale(dp_dx_perp, dy[axis]))
        return b.scale(g, inv)

    along = b.div(b.vmath("DOT_PRODUCT", strand, n),
                  b.maximum(b.vmath("DOT_PRODUCT", v, n), technique.MIN_DRIFT_COS))
    w = b.vmath("SUBTRACT", strand, b.scale(v, along))
    drift = b.node("ShaderNodeCombineXYZ")
    b.link(b.vmath("DOT_PRODUCT", grad("X"), w), drift.inputs["X"])
    b.link(b.vmath("DOT_PRODUCT", grad("Y"), w), drift.inputs["Y"])
    return drift.outputs[0]


# The technique's functions that `furbake fur` uses, each its own node group named after the
# CPU reference function it ports (furbake_technique::reference, same arguments), so that
# tests/blender/conformance.py can evaluate each one: name: (inputs, output, build).
FUNCTIONS = {
    "alpha_fit": ((("Noise", F), ("Layer", F), ("Density", F)), ("Alpha", F), _alpha_fit),
    "strand_alpha": ((("Height", F), ("Dist", F), ("Layer", F), ("Density", F)), ("Alpha", F),
                     _strand_alpha),
    "slab_alpha": ((("Alpha", F), ("Reference Shells", F), ("Shells", F)), ("Alpha", F),
                   _slab_alpha),
    "slab_floor": ((("Layer", F), ("Shells", F)), ("Layer", F), _slab_floor),
    "slab_centre": ((("Layer", F), ("Shells", F)), ("Layer", F), _slab_centre),
    "root_shadow": ((("Base", C), ("Shadow", C), ("Layer", F), ("Range", F)), ("Colour", C),
                    _root_shadow),
    "occlusion": ((("Layer", F),), ("Occlusion", F), _occlusion),
    "occluded_ambient": ((("SH", C), ("Shadow", C), ("Layer", F), ("Range", F)), ("Colour", C),
                         _occluded_ambient),
    "slab_drift": ((("V", V), ("N", V), ("Strand", V), ("dP dx", V), ("dP dy", V), ("dUV dx", V),
                    ("dUV dy", V)), ("Drift", V), _slab_drift),
}


def function_group_name(name):
    return "furbake " + name


def function_group(name):
    """The node group of one of FUNCTIONS (created once per blend file)."""
    inputs, (out_name, out_type), build = FUNCTIONS[name]
    group = bpy.data.node_groups.get(function_group_name(name))
    if group is not None and group.bl_idname == "ShaderNodeTree":
        # (Blender lists a group's outputs before its inputs.)
        sockets = [s for s in group.interface.items_tree if s.item_type == "SOCKET"]
        if ([s.name for s in sockets if s.in_out == "INPUT"] == [s for s, _ in inputs]
                and [s.name for s in sockets if s.in_out == "OUTPUT"] == [out_name]):
            return group
    group = bpy.data.node_groups.new(function_group_name(name), "ShaderNodeTree")
    for socket, kind in inputs:
        group_socket(group, socket, "INPUT", kind)
    group_socket(group, out_name, "OUTPUT", out_type)
    b = NodeBuilder(group)
    gi = b.node("NodeGroupInput")
    go = b.node("NodeGroupOutput")
    b.link(build(b, *(gi.outputs[s] for s, _ in inputs)), go.inputs[out_name])
    return group


def slab_samples(reference_shells, shells):
    """How many sub-slabs a strands shell integrates its slab in: ceil(reference_shells /
    shells), 1..MAX_SLAB_SAMPLES (furbake_technique::reference::slab_samples)."""
    m = math.ceil(reference_shells / max(shells, 1e-6) - 1e-3)
    return int(min(max(m, 1), technique.MAX_SLAB_SAMPLES))


def sub_slab_inputs(j):
    """The `furbake fur` group's inputs for sub-slab j's texel: (colour, alpha) socket names."""
    return "Noise %d" % j, "Noise Alpha %d" % j


def technique_group_name(samples=1):
    return GROUP_NAME if samples <= 1 else "%s (%d sub-slabs)" % (GROUP_NAME, samples)


def technique_group(samples=1):
    """The shared node group for strands shells of `samples` sub-slabs (slab_samples; created
    once per blend file and count): the viewer's loop over them, unrolled. Sub-slab j >= 1
    reads its texel from the inputs "Noise j" and "Noise Alpha j" (the material samples them
    along the view ray: `build_fur_material`)."""
    name = technique_group_name(samples)
    group = bpy.data.node_groups.get(name)
    if (group is not None and group.bl_idname == "ShaderNodeTree"
            and "Reference Shells" in group.interface.items_tree
            and getattr(group.interface.items_tree.get("Occlusion"), "default_value", 1.0) == 0.0
            and all(sub_slab_inputs(j)[0] in group.interface.items_tree for j in range(1, samples))):
        return group
    # (A group saved by an older add-on, without the slab inputs, with the occlusion on by
    # default or with one texel for every sub-slab, is left to its materials.)
    group = bpy.data.node_groups.new(name, "ShaderNodeTree")
    f, c = F, C
    group_socket(group, "Layer", "INPUT", f, 0.0, description="layer k / N (TEXCOORD_1.x): 0 skin, 1 tips")
    group_socket(group, "Noise", "INPUT", c, (0.0, 0.0, 0.0), description="noise texture RGB (non-colour)")
    group_socket(group, "Noise Alpha", "INPUT", f, 0.0, description="noise texture A")
    group_socket(group, "Strands", "INPUT", f, 0.0, 0.0, 1.0,
                 description="noise_kind: 0 classic (alpha fit), 1 strands")
    group_socket(group, "Density", "INPUT", f, technique.DEFAULTS["density"], 0.0,
                 description="shader_defaults.density x the density factor (TEXCOORD_2.y)")
    group_socket(group, "Fin", "INPUT", f, 0.0, 0.0, 1.0, description="TEXCOORD_1.y: 1 on fin vertices")
    group_socket(group, "Fin Power", "INPUT", f, FIN_POWER, 0.0)
    group_socket(group, "Shells", "INPUT", f, 32.0, 1.0,
                 description="the shells drawn (extras.furbake.shells)")
    group_socket(group, "Reference Shells", "INPUT", f, 32.0, 1.0,
                 description="extras.furbake.reference_shells: the count the look is authored at")
    group_socket(group, "Base Colour", "INPUT", c, technique.DEFAULTS["base_colour"])
    group_socket(group, "Shadow Colour", "INPUT", c, technique.DEFAULTS["shadow_colour"])
    group_socket(group, "Shadow Range", "INPUT", f, technique.DEFAULTS["shadow_range"], 0.0)
    group_socket(group, "Occlusion", "INPUT", f, 0.0, 0.0, 1.0,
                 description="weight of the technique's layer occlusion on the albedo (0: as the "
                 "viewer, which occludes the ambient only; 1 darkens the sun's light too)")
    for j in range(1, samples):
        noise_j, alpha_j = sub_slab_inputs(j)
        group_socket(group, noise_j, "INPUT", c, (0.0, 0.0, 0.0),
                     description="noise texture RGB where the view ray crosses sub-slab %d" % j)
        group_socket(group, alpha_j, "INPUT", f, 0.0,
                     description="noise texture A where the view ray crosses sub-slab %d" % j)
    group_socket(group, "Alpha", "OUTPUT", f)
    group_socket(group, "Albedo", "OUTPUT", c)

    b = NodeBuilder(group)
    gi = b.node("NodeGroupInput")
    go = b.node("NodeGroupOutput")
    l = gi.outputs["Layer"]
    d = gi.outputs["Density"]
    n = b.node("ShaderNodeSeparateColor", {0: gi.outputs["Noise"]}).outputs[0]  # R: n or h
    a = gi.outputs["Noise Alpha"]
    kind = gi.outputs["Strands"]
    fin = gi.outputs["Fin"]
    shells = gi.outputs["Shells"]

    def fn(name, *args):
        return b.call(function_group(name), *args)

    # A strands shell stands for its slab ((k-1)/N, k/N]: shell_slab integrates the slab's
    # column top down in `samples` sub-slabs, each a shell of the finer stack N * samples
    # (tested at its floor, with its slab's opacity) over the ones below, and shades at their
    # opacity-weighted mean layer. Classic noise is the sheet of its own layer; fins keep l.
    ref = gi.outputs["Reference Shells"]
    fine = b.mul(shells, float(samples))
    def strand_dist(h, alpha):
        # strands: dist = saturate(1 - A / h) (1 between strands, where h = A = 0).
        return b.saturate(b.sub(1.0, b.div(alpha, b.maximum(h, 1e-4))))

    dist = strand_dist(n, a)
    through, column, weighted = 1.0, None, None
    for j in range(samples):
        top = b.maximum(b.sub(l, b.div(float(j), fine)), 0.0) if j else l
        # Sub-slab j's texel (shell_slab_column): the fragment's own for j = 0.
        if j:
            noise_j, alpha_j = sub_slab_inputs(j)
            n_j = b.node("ShaderNodeSeparateColor", {0: gi.outputs[noise_j]}).outputs[0]
            dist_j = strand_dist(n_j, gi.outputs[alpha_j])
        else:
            n_j, dist_j = n, dist
        sub = fn("slab_alpha", fn("strand_alpha", n_j, dist_j, fn("slab_floor", top, fine), d), ref, fine)
        sub = b.mul(sub, through) if j else sub
        at = b.mul(sub, fn("slab_centre", top, fine))
        column = b.add(column, sub) if j else sub
        weighted = b.add(weighted, at) if j else at
        if j + 1 < samples:
            through = b.sub(through, sub)
    # The mean layer; l where the column is empty (nothing of it shows).
    shows = b.math("GREATER_THAN", column, 0.0)
    column_l = b.add(l, b.mul(shows, b.sub(b.div(weighted, b.maximum(column, 1e-20)), l)))
    strands_shell = b.mul(kind, b.sub(1.0, fin))
    shade_l = b.add(l, b.mul(strands_shell, b.sub(column_l, l)))

    classic = fn("alpha_fit", n, l, d)
    # A shell has its slab's opacity (FORMAT.md "Shell opacity").
    slab = b.add(b.mul(fn("slab_alpha", classic, ref, shells), b.sub(1.0, kind)), b.mul(column, kind))
    # A fin: the texel's own coverage at l.
    alpha = b.saturate(b.add(b.mul(classic, b.sub(1.0, kind)),
                             b.mul(fn("strand_alpha", n, dist, l, d), kind)))

    # Fins show only near silhouettes: (1 - |V.N|)^power, on fin vertices only.
    geo = b.node("ShaderNodeNewGeometry")
    facing = b.math("ABSOLUTE", b.vmath("DOT_PRODUCT", geo.outputs["Incoming"], geo.outputs["Normal"]))
    fin_weight = b.power(b.saturate(b.sub(1.0, facing)), gi.outputs["Fin Power"])
    alpha = b.add(b.mul(slab, b.sub(1.0, fin)), b.mul(b.mul(alpha, fin), fin_weight))
    # Single-sided like the viewer: a shell's inside would add a second layer of coverage.
    alpha = b.mul(alpha, b.sub(1.0, geo.outputs["Backfacing"]))
    b.link(alpha, go.inputs["Alpha"])

    # Albedo: per-strand tint, root shadow, layer occlusion (at the shading layer).
    tint = b.add(b.sub(1.0, kind), b.mul(kind, b.add(0.8, b.mul(0.4, n))))
    base = b.mix_colour(tint, (0.0, 0.0, 0.0), gi.outputs["Base Colour"])
    shadow = gi.outputs["Shadow Colour"]
    rng = gi.outputs["Shadow Range"]
    root = fn("root_shadow", base, shadow, shade_l, rng)
    occluded = fn("occluded_ambient", (1.0, 1.0, 1.0), shadow, shade_l, rng)
    occluded = b.mix_colour(gi.outputs["Occlusion"], (1.0, 1.0, 1.0), occluded)
    albedo = b.multiply_colour(root, occluded)
    b.link(albedo, go.inputs["Albedo"])
    return group


def base_colour_texture(material):
    """(image texture node or None, linear RGB factor) of a material's base colour, as
    Blender's glTF importer builds it: a Principled BSDF whose Base Color is a factor, a
    texture, or the texture multiplied by the factor (a Mix node, MULTIPLY)."""
    if material is None or not material.use_nodes:
        return None, (0.8, 0.8, 0.8)
    bsdf = next((n for n in material.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"), None)
    if bsdf is None:
        return None, (0.8, 0.8, 0.8)
    socket = bsdf.inputs["Base Color"]
    if socket.is_linked and socket.links[0].from_node.name.startswith(ROOT_SHADOW_NODE):
        # A skin shade_skin darkened: its own colour is what the root shadow multiplies.
        socket = socket.links[0].from_node.inputs[6]
    if not socket.is_linked:
        return None, tuple(socket.default_value[:3])
    texture, factor = None, (1.0, 1.0, 1.0)
    stack, seen = [socket.links[0].from_node], set()
    while stack:
        node = stack.pop()
        if node.name in seen:
            continue
        seen.add(node.name)
        if node.bl_idname == "ShaderNodeTexImage" and node.image is not None and texture is None:
            texture = node
            continue
        if node.bl_idname == "ShaderNodeMix" and node.data_type == "RGBA" and node.blend_type == "MULTIPLY":
            for s in (node.inputs[6], node.inputs[7]):
                if not s.is_linked:
                    factor = tuple(s.default_value[:3])
        if node.bl_idname == "ShaderNodeVertexColor":
            continue
        for s in node.inputs:
            if s.is_linked:
                stack.append(s.links[0].from_node)
    return texture, factor


def base_colour_source(material):
    """(image or None, linear RGB factor) of a material's base colour."""
    texture, factor = base_colour_texture(material)
    return (texture.image if texture is not None else None), factor


def _texture_transform(texture):
    """The Mapping node between a texture and its UV map (KHR_texture_transform), or None."""
    socket = texture.inputs["Vector"]
    if socket.is_linked and socket.links[0].from_node.bl_idname == "ShaderNodeMapping":
        return socket.links[0].from_node
    return None


def shade_skin(material, info):
    """The skin is the technique's layer 0: its base colour takes the root shadow
    `root_shadow(base, shadow_colour, 0, range) = shadow_colour * base`, as the viewer's
    `shade_skin` does. A multiply node is put in front of the Principled BSDF's Base Color
    (once: the material is marked)."""
    if material is None or not material.use_nodes or material.get("furbake_skin_shaded"):
        return False
    nt = material.node_tree
    bsdf = next((n for n in nt.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled"), None)
    if bsdf is None:
        return False
    b = NodeBuilder(nt)
    socket = bsdf.inputs["Base Color"]
    source = socket.links[0].from_socket if socket.is_linked else tuple(socket.default_value[:3])
    shadow = b.mix_colour(0.0, info["shadow_colour"], (1.0, 1.0, 1.0))
    shaded = b.multiply_colour(source, shadow)
    shaded.node.label = "furbake root shadow (layer 0)"
    shaded.node.name = ROOT_SHADOW_NODE
    b.link(shaded, socket)
    material["furbake_skin_shaded"] = 1
    return True


def noise_image(material):
    """The noise texture of an imported furbake_fur material (its base colour texture)."""
    image, _ = base_colour_source(material)
    if image is None and material is not None and material.use_nodes:
        image = next((n.image for n in material.node_tree.nodes
                      if n.bl_idname == "ShaderNodeTexImage" and n.image is not None), None)
    return image


def _sub_slab_texels(b, uv, tex, gin, mesh, shells, samples):
    """Links sub-slab j's texel into the group: the noise at `uv + drift * j / (samples *
    shells)`, where the view ray crosses the finer stack's shell j (`slab_drift`, from the
    corner attributes of `add_drift_attributes`, carried into the world). A mesh without them
    (version 1) reads every sub-slab at the fragment's own texel `tex`."""
    if not {DP_DU, DP_DV, STRAND} <= {a.name for a in mesh.attributes}:
        for j in range(1, samples):
            noise_j, alpha_j = sub_slab_inputs(j)
            b.link(tex.outputs["Color"], gin[noise_j])
            b.link(tex.outputs["Alpha"], gin[alpha_j])
        return

    def world(name):
        read = b.node("ShaderNodeAttribute", attribute_type="GEOMETRY", attribute_name=name)
        to_world = b.node("ShaderNodeVectorTransform", vector_type="VECTOR",
                          convert_from="OBJECT", convert_to="WORLD")
        b.link(read.outputs["Vector"], to_world.inputs["Vector"])
        return to_world.outputs["Vector"]

    # The strand as grown: times the object's own motion modifier's Growth (read by its RNA
    # path), 1 without the modifier (the path reads 0 then; at Growth 0 no shell is left).
    growth = b.node("ShaderNodeAttribute", attribute_type="OBJECT",
                    attribute_name=growth_path()).outputs["Fac"]
    growth = b.add(growth, b.math("LESS_THAN", growth, 1e-6))
    geo = b.node("ShaderNodeNewGeometry")
    # The UV's frame in the surface is the mesh's: dP/du and dP/dv with dUV (1, 0) and (0, 1).
    drift = b.call(function_group("slab_drift"), geo.outputs["Incoming"], geo.outputs["Normal"],
                   b.scale(world(STRAND), growth), world(DP_DU), world(DP_DV),
                   (1.0, 0.0, 0.0), (0.0, 1.0, 0.0))
    fine = float(samples * max(shells, 1))
    for j in range(1, samples):
        at = b.vmath("ADD", uv.outputs["UV"], b.scale(drift, j / fine))
        read = b.node("ShaderNodeTexImage", image=tex.image, interpolation=tex.interpolation,
                      extension=tex.extension)
        b.link(at, read.inputs["Vector"])
        noise_j, alpha_j = sub_slab_inputs(j)
        b.link(read.outputs["Color"], gin[noise_j])
        b.link(read.outputs["Alpha"], gin[alpha_j])


def growth_path():
    """The RNA path, from an object, of its motion modifier's Growth input."""
    return 'modifiers["%s"]["%s"]' % (motion.MODIFIER_NAME,
                                       motion.socket_id(motion.motion_group(), "Growth"))


def add_drift_attributes(mesh, info, length):
    """Stores what a strands shell's view-ray column reads (`_sub_slab_texels`) on a fur mesh
    as corner attributes, in object space: DP_DU and DP_DV, each triangle's derivatives of
    position in the fur UV (TEXCOORD_0 as Blender's UV map has it), and STRAND, the strand over
    its whole length `_FUR * length * TEXCOORD_2.x` (FORMAT.md; `length` in the mesh's units).
    Only where the look needs it: strands noise below its reference shell count, a file with
    `_FUR` (version 2 on). Returns whether it stored them."""
    if (info.noise_kind != fmt.NOISE_STRANDS or slab_samples(info.reference_shells, info.shells) <= 1
            or fmt.FUR not in mesh.attributes or fmt.UV_MAIN not in mesh.uv_layers
            or fmt.UV_FACTORS not in mesh.uv_layers):
        return False
    corners = len(mesh.loops)
    co = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
    mesh.vertices.foreach_get("co", co)
    co = co.reshape(-1, 3)
    corner_vertex = np.empty(corners, dtype=np.int64)
    mesh.loops.foreach_get("vertex_index", corner_vertex)
    uv = np.empty(corners * 2, dtype=np.float64)
    mesh.uv_layers[fmt.UV_MAIN].data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 2)
    mesh.calc_loop_triangles()
    tris = np.empty(len(mesh.loop_triangles) * 3, dtype=np.int64)
    mesh.loop_triangles.foreach_get("loops", tris)
    tris = tris.reshape(-1, 3)
    # P(u, v) is linear over a triangle: e1 = dP/du du1 + dP/dv dv1, e2 likewise; solved.
    p = co[corner_vertex[tris]]
    t = uv[tris]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    (du1, dv1), (du2, dv2) = (t[:, 1] - t[:, 0]).T, (t[:, 2] - t[:, 0]).T
    det = du1 * dv2 - du2 * dv1
    # A triangle without UV area has no frame: no drift there.
    inv = np.divide(1.0, det, out=np.zeros_like(det), where=np.abs(det) > 1e-12)[:, None]
    dp_du = (e1 * dv2[:, None] - e2 * dv1[:, None]) * inv
    dp_dv = (e2 * du1[:, None] - e1 * du2[:, None]) * inv
    fur = mesh.attributes[fmt.FUR]
    if fur.data_type == "FLOAT_COLOR":  # version 2: a VEC4 (xyz the direction)
        d = np.empty(len(mesh.vertices) * 4, dtype=np.float64)
        fur.data.foreach_get("color", d)
        d = d.reshape(-1, 4)[:, :3]
    else:
        d = np.empty(len(mesh.vertices) * 3, dtype=np.float64)
        fur.data.foreach_get("vector", d)
        d = d.reshape(-1, 3)
    # The importer turns POSITION and NORMAL into Blender's axes but copies `_FUR` as the file
    # has it, in glTF's.
    d = np.stack(motion.blender_axes(d.T), axis=1)
    factors = np.empty(corners * 2, dtype=np.float64)
    mesh.uv_layers[fmt.UV_FACTORS].data.foreach_get("uv", factors)
    strand = d[corner_vertex] * (length * factors.reshape(-1, 2)[:, 0])[:, None]
    for name, per_triangle in ((DP_DU, dp_du), (DP_DV, dp_dv), (STRAND, None)):
        if per_triangle is not None:
            values = np.zeros((corners, 3))
            values[tris.reshape(-1)] = np.repeat(per_triangle, 3, axis=0)
        else:
            values = strand
        if name in mesh.attributes:
            mesh.attributes.remove(mesh.attributes[name])
        mesh.attributes.new(name, "FLOAT_VECTOR", "CORNER").data.foreach_set(
            "vector", values.astype(np.float32).reshape(-1))
    return True


def build_fur_material(material, info, mesh, skin_material):
    """Rebuilds an imported `furbake_fur` material's nodes into the technique.

    `info` is the file's FurInfo, `skin_material` the material whose base colour the fur
    takes (its texture times its factor; version 2 unless `fur_colour_override`); the noise
    image stays the material's own. Version 2 reads what FORMAT.md v2 guarantees on every fur
    vertex (`_FUR`, TEXCOORD_1, TEXCOORD_2), so one material serves every mesh that uses it;
    version 1 reads what `mesh` has."""
    noise = noise_image(material)
    if noise is None:
        raise ValueError("material %r has no noise texture" % material.name)
    # The noise is data, not colour; RGB and A are separate channels (FORMAT.md).
    noise.colorspace_settings.name = "Non-Color"
    noise.alpha_mode = "CHANNEL_PACKED"
    v2 = info.format_version >= 2
    if v2 and info.fur_colour_override:
        skin_texture, skin_factor = None, tuple(info["base_colour"])
    elif skin_material is not None:
        skin_texture, skin_factor = base_colour_texture(skin_material)
    elif v2:
        skin_texture, skin_factor = None, tuple(info["base_colour"])
    else:
        # Version 1 without one skin to take the colour from: the fur material's own factor.
        skin_texture, skin_factor = None, base_colour_source(material)[1]

    tree = material.node_tree
    tree.nodes.clear()
    b = NodeBuilder(tree)
    samples = slab_samples(info.reference_shells, info.shells) if info.noise_kind == fmt.NOISE_STRANDS else 1
    group = b.node("ShaderNodeGroup", node_tree=technique_group(samples))
    group.label = "furbake fur"
    gin = group.inputs

    # TEXCOORD_0: the noise coordinates (version 2: the fur UV; version 1: the input's UVs).
    uv = b.node("ShaderNodeUVMap", uv_map=fmt.UV_MAIN)
    tex = b.node("ShaderNodeTexImage", image=noise, interpolation="Linear", extension="REPEAT")
    b.link(uv.outputs["UV"], tex.inputs["Vector"])
    b.link(tex.outputs["Color"], gin["Noise"])
    b.link(tex.outputs["Alpha"], gin["Noise Alpha"])
    if samples > 1:
        _sub_slab_texels(b, uv, tex, gin, mesh, info.shells, samples)

    names = {a.name for a in mesh.attributes}
    copy = b.node("ShaderNodeUVMap", uv_map=fmt.UV_LAYER_COPY)
    xyz = b.node("ShaderNodeSeparateXYZ", {0: copy.outputs["UV"]})
    if v2 or fmt.UV_LAYER_COPY in mesh.uv_layers:
        # Blender's importer flips V (v -> 1 - v): the fin tag TEXCOORD_1.y is 1 - Y here.
        b.link(b.sub(1.0, xyz.outputs["Y"]), gin["Fin"])
    if v2:
        # The layer: TEXCOORD_1.x (versions 2 and 3; the importer leaves x unflipped).
        b.link(xyz.outputs["X"], gin["Layer"])
        # TEXCOORD_2.y, the density factor (flipped by the importer: 1 - Y).
        factors = b.node("ShaderNodeUVMap", uv_map=fmt.UV_FACTORS)
        fxyz = b.node("ShaderNodeSeparateXYZ", {0: factors.outputs["UV"]})
        b.link(b.mul(b.sub(1.0, fxyz.outputs["Y"]), info["density"]), gin["Density"])
    else:
        if fmt.LAYER in names:
            layer = b.node("ShaderNodeAttribute", attribute_type="GEOMETRY", attribute_name=fmt.LAYER)
            b.link(layer.outputs["Fac"], gin["Layer"])
        else:
            b.link(xyz.outputs["X"], gin["Layer"])
        if fmt.FUR_MASK in names:
            mask = b.node("ShaderNodeAttribute", attribute_type="GEOMETRY", attribute_name=fmt.FUR_MASK)
            mxyz = b.node("ShaderNodeSeparateXYZ", {0: mask.outputs["Vector"]})
            b.link(b.mul(mxyz.outputs["Y"], info["density"]), gin["Density"])
        else:
            gin["Density"].default_value = info["density"]
    gin["Strands"].default_value = 1.0 if info.noise_kind == fmt.NOISE_STRANDS else 0.0
    gin["Shells"].default_value = float(max(info.shells, 1))
    gin["Reference Shells"].default_value = float(max(info.reference_shells, 1))
    gin["Shadow Colour"].default_value = tuple(info["shadow_colour"]) + (1.0,)
    gin["Shadow Range"].default_value = info["shadow_range"]

    # The fur's colour is the skin's: its base colour texture (version 2 at TEXCOORD_3, the
    # skin's UV carried on each fur vertex; version 1 at TEXCOORD_0) times its factor.
    if skin_texture is not None:
        skin_tex = b.node("ShaderNodeTexImage", image=skin_texture.image,
                          interpolation=skin_texture.interpolation, extension=skin_texture.extension)
        skin_uv = b.node("ShaderNodeUVMap", uv_map=fmt.UV_SKIN_COLOUR if v2 else fmt.UV_MAIN)
        vector = skin_uv.outputs["UV"]
        # Version 1 reads the input's own UVs: the skin's KHR_texture_transform is copied.
        # TEXCOORD_3 (version 2 on) has it applied already (FORMAT.md "Colour").
        transform = None if v2 else _texture_transform(skin_texture)
        if transform is not None:
            mapping = b.node("ShaderNodeMapping", vector_type=transform.vector_type)
            for key in ("Location", "Rotation", "Scale"):
                mapping.inputs[key].default_value = transform.inputs[key].default_value
            b.link(vector, mapping.inputs["Vector"])
            vector = mapping.outputs["Vector"]
        b.link(vector, skin_tex.inputs["Vector"])
        b.link(b.multiply_colour(skin_tex.outputs["Color"], tuple(skin_factor)), gin["Base Colour"])
    else:
        gin["Base Colour"].default_value = tuple(skin_factor) + (1.0,)

    gin["Occlusion"].default_value = 0.0
    bsdf = b.node("ShaderNodeBsdfPrincipled")
    # The viewer's direct diffuse is albedo * (1 - specular_strength): the specular's weight
    # comes out of the diffuse (Principled's own layering takes only its Fresnel's ~2 %).
    diffuse = b.multiply_colour(group.outputs["Albedo"], (1.0 - info["specular_strength"],) * 3)
    b.link(diffuse, bsdf.inputs["Base Color"])
    # The viewer's strand highlight is the fibre's colour (docs/technique.md "Strand specular").
    b.link(group.outputs["Albedo"], bsdf.inputs["Specular Tint"])
    bsdf.inputs["Roughness"].default_value = info["roughness"]
    bsdf.inputs["Specular IOR Level"].default_value = info["specular_strength"]
    translucent = b.node("ShaderNodeBsdfTranslucent")
    b.link(b.mix_colour(info["sss_intensity"], (0.0, 0.0, 0.0), group.outputs["Albedo"]),
           translucent.inputs["Color"])
    lit = b.node("ShaderNodeAddShader")
    b.link(bsdf.outputs[0], lit.inputs[0])
    b.link(translucent.outputs[0], lit.inputs[1])
    transparent = b.node("ShaderNodeBsdfTransparent")
    mix = b.node("ShaderNodeMixShader")
    b.link(group.outputs["Alpha"], mix.inputs["Fac"])
    b.link(transparent.outputs[0], mix.inputs[1])
    b.link(lit.outputs[0], mix.inputs[2])
    out = b.node("ShaderNodeOutputMaterial")
    b.link(mix.outputs[0], out.inputs["Surface"])

    # EEVEE: blend in the file's index order (inner shells first, FORMAT.md "Draw order"),
    # back faces culled as in the viewer; shadows see the strands, not the whole shell.
    material.surface_render_method = "BLENDED"
    material.use_backface_culling = True
    material.use_transparency_overlap = True
    material.use_transparent_shadow = True
    material["furbake_material"] = 1
    # Which skin the colour comes from (none: shader_defaults.base_colour), for the user.
    material["furbake_skin"] = skin_material.name if skin_material is not None and not (
        v2 and info.fur_colour_override) else ""
    return material
