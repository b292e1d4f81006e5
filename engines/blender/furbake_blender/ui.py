"""Panels: the fur's facts, the render-settings warning and the motion button."""

import bpy

from . import motion, render


def _draw(layout, context, obj):
    scene = context.scene
    render.draw_warning(layout, scene)
    if obj is not None and obj.get(render.SHELLS_KEY):
        col = layout.column(align=True)
        col.label(text="%d shells, %s noise, format v%d" % (
            obj[render.SHELLS_KEY], obj.get("furbake_noise_kind", "?"), obj.get("furbake_format_version", 1)))
        if motion.MODIFIER_NAME in obj.modifiers:
            col.label(text="Gravity and lag: modifier '%s'" % motion.MODIFIER_NAME)
            if motion.JOINT_MODIFIER_NAME in obj.modifiers:
                col.label(text="Lag per joint: modifier '%s'" % motion.JOINT_MODIFIER_NAME)
            col.operator("object.furbake_bake_motion", icon="ANIM")


class _FurbakePanel:
    """Where the add-on's panels sit: the Properties editor, under one label."""

    bl_label = "furbake fur"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"


class OBJECT_PT_furbake(_FurbakePanel, bpy.types.Panel):
    bl_context = "object"

    @classmethod
    def poll(cls, context):
        return context.object is not None and bool(context.object.get(render.SHELLS_KEY))

    def draw(self, context):
        _draw(self.layout, context, context.object)


class RENDER_PT_furbake(_FurbakePanel, bpy.types.Panel):
    bl_context = "render"

    @classmethod
    def poll(cls, context):
        return bool(render.fur_objects(context.scene))

    def draw(self, context):
        if not render.draw_warning(self.layout, context.scene):
            self.layout.label(text="Transparent bounces: %d (fur needs %d)" % (
                context.scene.cycles.transparent_max_bounces, render.scene_needs(context.scene)),
                icon="CHECKMARK")
        self.layout.operator("scene.furbake_preview_rig", icon="LIGHT_SUN")
