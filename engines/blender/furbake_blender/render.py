"""Render settings the fur needs, and the check behind the UI warning.

Cycles stops a path after `transparent_max_bounces` transparent surfaces and returns black: a
view ray through N alpha-masked shells crosses each shell up to twice (its front and its
transparent back face), so the fur needs about 2 N transparent bounces (Cycles' default, 8,
paints 32-shell fur as a black silhouette). Shadow rays pass the same surfaces.
"""

import bpy

SHELLS_KEY = "furbake_shells"
# Cycles' largest transparent_max_bounces.
CYCLES_MAX_TRANSPARENT = 1024
# Headroom for fins and a concave spot where a ray meets the same shell again.
HEADROOM = 8


def needed_transparent_bounces(shells):
    return min(CYCLES_MAX_TRANSPARENT, 2 * int(shells) + HEADROOM)


def fur_objects(scene):
    return [o for o in scene.objects if o.get(SHELLS_KEY)]


def scene_needs(scene):
    """The transparent bounces the scene's fur needs (0 without fur)."""
    return max((needed_transparent_bounces(o[SHELLS_KEY]) for o in fur_objects(scene)), default=0)


def shortfall(scene):
    """(needed, set) when the scene keeps fewer transparent bounces than its fur needs."""
    need = scene_needs(scene)
    have = scene.cycles.transparent_max_bounces
    return (need, have) if have < need else None


def apply(scene):
    """Raises Cycles' transparent bounces to what the fur needs (never lowers them)."""
    need = scene_needs(scene)
    if scene.cycles.transparent_max_bounces < need:
        scene.cycles.transparent_max_bounces = need
    return scene.cycles.transparent_max_bounces


class SCENE_OT_furbake_render_settings(bpy.types.Operator):
    """Raise Cycles' transparent bounces to what the scene's fur needs"""

    bl_idname = "scene.furbake_render_settings"
    bl_label = "Set transparent bounces for fur"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        value = apply(context.scene)
        self.report({"INFO"}, "furbake: transparent bounces = %d" % value)
        return {"FINISHED"}


def draw_warning(layout, scene):
    """The UI warning: fur renders black in Cycles with too few transparent bounces."""
    gap = shortfall(scene)
    if gap is None:
        return False
    need, have = gap
    box = layout.box()
    box.alert = True
    box.label(text="Fur renders black in Cycles: %d transparent bounces, needs %d" % (have, need),
              icon="ERROR")
    box.operator(SCENE_OT_furbake_render_settings.bl_idname, icon="CHECKMARK")
    return True
