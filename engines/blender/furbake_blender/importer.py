"""`bpy.ops.import_scene.furbake`: Blender's glTF importer, then the fur set up for rendering."""

import os

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import format as fmt
from . import import_fix, material, motion, render


def _gltf_importer_ready():
    if hasattr(bpy.ops.import_scene, "gltf"):
        try:
            bpy.ops.import_scene.gltf.get_rna_type()
            return True
        except (KeyError, AttributeError):
            pass
    import addon_utils

    addon_utils.enable("io_scene_gltf2", default_set=True)
    return hasattr(bpy.ops.import_scene, "gltf")


def find_fur(objects):
    """[(object, [(slot index, fur material, FurInfo)], skin material or None)] for every
    mesh object whose material slots hold a furbake_fur material (extras.furbake)."""
    found = []
    for obj in objects:
        if obj.type != "MESH":
            continue
        mesh = obj.data
        furs, skins = [], []
        for i, slot in enumerate(obj.material_slots):
            extras = fmt.fur_extras(slot.material)
            if extras is not None:
                furs.append((i, slot.material, fmt.FurInfo(extras)))
            elif slot.material is not None:
                skins.append(slot.material)
        if not furs:
            extras = fmt.fur_extras(mesh)
            if extras is None:
                continue
            # Extras on the mesh but not on a material: the fur primitive is named by index.
            index = int(extras.get("primitives", {}).get("fur", -1))
            if 0 <= index < len(obj.material_slots) and obj.material_slots[index].material:
                furs.append((index, obj.material_slots[index].material, fmt.FurInfo(extras)))
                skins = [s.material for j, s in enumerate(obj.material_slots) if j != index and s.material]
        if furs:
            found.append((obj, furs, skins[0] if len(skins) == 1 else None))
    return found


class IMPORT_SCENE_OT_furbake(bpy.types.Operator, ImportHelper):
    """Import a furbake file (glTF with baked shell fur) with the fur's material, motion and
    render settings"""

    bl_idname = "import_scene.furbake"
    bl_label = "Import furbake fur"
    bl_options = {"REGISTER", "UNDO", "PRESET"}

    filename_ext = ".glb"
    filter_glob: StringProperty(default="*.glb;*.gltf", options={"HIDDEN"})
    adjust_render_settings: BoolProperty(
        name="Set render settings",
        description="Raise Cycles' transparent bounces to what the fur needs "
                    "(otherwise the fur renders black, and the Render panel warns)",
        default=True,
    )
    shade_skin: BoolProperty(
        name="Root shadow on the skin",
        description="Darken the furry skin by the fur's shadow colour (the technique's layer 0, "
                    "as furbake's viewer draws it)",
        default=True,
    )
    add_motion: BoolProperty(
        name="Gravity and lag modifier",
        description="Add the 'furbake motion' Geometry Nodes modifier",
        default=True,
    )

    def execute(self, context):
        path = bpy.path.abspath(self.filepath)
        if not os.path.isfile(path):
            self.report({"ERROR"}, "furbake: no such file: %s" % path)
            return {"CANCELLED"}
        if not _gltf_importer_ready():
            self.report({"ERROR"}, "furbake: Blender's glTF importer (io_scene_gltf2) is not available")
            return {"CANCELLED"}
        before = set(bpy.data.objects)
        with import_fix.ordered_custom_attributes():
            try:
                result = bpy.ops.import_scene.gltf(filepath=path)
            except RuntimeError as e:
                self.report({"ERROR"}, "furbake: the glTF importer failed on %s: %s" % (path, e))
                return {"CANCELLED"}
        if "FINISHED" not in result:
            self.report({"ERROR"}, "furbake: the glTF importer did not import %s" % path)
            return {"CANCELLED"}
        new_objects = [o for o in bpy.data.objects if o not in before]
        found = find_fur(new_objects)
        if not found:
            self.report({"WARNING"}, "furbake: %s has no furbake fur (no material or mesh with "
                                     "extras.furbake); imported as plain glTF" % os.path.basename(path))
            return {"FINISHED"}

        scene = context.scene
        shells = 0
        for obj, furs, skin in found:
            for _, fur_material, info in furs:
                if info.format_version not in fmt.FORMAT_VERSIONS:
                    self.report({"WARNING"}, "furbake: %s is format version %d; this add-on knows %s" % (
                        os.path.basename(path), info.format_version, fmt.FORMAT_VERSIONS))
                try:
                    material.build_fur_material(fur_material, info, obj.data, skin)
                except ValueError as e:
                    self.report({"WARNING"}, "furbake: %s: %s; the fur keeps the importer's material" % (
                        os.path.basename(path), e))
                shells = max(shells, info.shells)
            if self.shade_skin and skin is not None:
                material.shade_skin(skin, furs[0][2])
            info = furs[0][2]
            obj[render.SHELLS_KEY] = max(i.shells for _, _, i in furs)
            obj["furbake_noise_kind"] = info.noise_kind
            obj["furbake_format_version"] = info.format_version
            if self.add_motion:
                motion.add_modifier(obj, info)
                motion.bake_velocity(scene, obj)

        if self.adjust_render_settings:
            render.apply(scene)
        gap = render.shortfall(scene)
        if gap is not None:
            self.report({"WARNING"}, "furbake: Cycles keeps %d transparent bounces; the fur needs %d "
                                     "or renders black (Render properties > furbake fur)" % (gap[1], gap[0]))
        self.report({"INFO"}, "furbake: %d fur object(s), up to %d shells" % (len(found), shells))
        return {"FINISHED"}


class OBJECT_OT_furbake_bake_motion(bpy.types.Operator):
    """Keyframe the fur's lag from this object's animated motion over the scene's frame range"""

    bl_idname = "object.furbake_bake_motion"
    bl_label = "Update fur lag from animation"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and motion.MODIFIER_NAME in obj.modifiers

    def execute(self, context):
        top = motion.bake_velocity(context.scene, context.object)
        self.report({"INFO"}, "furbake: lag keyed, top speed %.3g units/s" % top)
        return {"FINISHED"}
