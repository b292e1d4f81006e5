"""`bpy.ops.import_scene.furbake`: Blender's glTF importer, then the fur set up for rendering."""

import os

import bpy
from bpy.props import BoolProperty, StringProperty
from bpy_extras.io_utils import ImportHelper

from . import format as fmt
from . import import_fix, joint_lag, material, motion, render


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


FUR_MATERIAL_PREFIX = "furbake_fur_"


def _skin_for(fur_material, info, skins, document):
    """The Blender material of the skin whose colour a fur material takes: version 2 names it
    (`skin_material`, a glTF index) and the skin primitive is in the same mesh, so it is one
    of the object's own slots; version 1 has one skin."""
    if info.format_version >= 2:
        wanted = []
        names = fmt.material_names(document)
        if info.skin_material is not None and info.skin_material in names:
            wanted.append(names[info.skin_material])
        # The writer names the fur material after its skin's: furbake_fur_<skin name>.
        own = fmt.base_name(fur_material.name)
        if own.startswith(FUR_MATERIAL_PREFIX):
            wanted.append(own[len(FUR_MATERIAL_PREFIX):])
        for name in wanted:
            matches = [m for m in skins if m.name == name] or \
                      [m for m in skins if fmt.base_name(m.name) == name]
            if len(matches) == 1:
                return matches[0]
    return skins[0] if len(skins) == 1 else None


def find_fur(objects, document=None):
    """[(object, [(slot index, fur material, FurInfo, skin material or None)])] for every mesh
    object whose material slots hold a furbake_fur material (extras.furbake). `document` is
    the file's glTF JSON (names the skin materials of version-2 files)."""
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
            elif slot.material is not None and slot.material not in skins:
                skins.append(slot.material)
        if not furs:
            extras = fmt.fur_extras(mesh)
            if extras is None:
                continue
            # Version 1 extras on the mesh but not on a material: the fur primitive by index.
            index = extras.get("primitives", {})
            index = int(index.get("fur", -1)) if isinstance(index, dict) else -1
            if 0 <= index < len(obj.material_slots) and obj.material_slots[index].material:
                furs.append((index, obj.material_slots[index].material, fmt.FurInfo(extras)))
                skins = [s.material for j, s in enumerate(obj.material_slots) if j != index and s.material]
        if furs:
            found.append((obj, [(i, m, info, _skin_for(m, info, skins, document))
                                for i, m, info in furs]))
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
        # Refused before the import: Blender's importer would fail on it with a message that
        # does not say what to do (FORMAT.md "Compressed files").
        document = fmt.gltf_document(path)
        unreadable = fmt.unreadable_extensions(document)
        if unreadable:
            self.report({"ERROR"}, "furbake: %s requires %s (a `furbake bake --compress` file), which "
                                   "Blender's glTF importer cannot decode: bake it again without "
                                   "--compress, or run `furbake decompress FILE -o PLAIN.glb`"
                                   % (path, ", ".join(unreadable)))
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
        found = find_fur(new_objects, document)
        if not found:
            self.report({"WARNING"}, "furbake: %s has no furbake fur (no material or mesh with "
                                     "extras.%s); imported as plain glTF"
                        % (os.path.basename(path), fmt.EXTRAS_KEY))
            return {"FINISHED"}

        scene = context.scene
        # The joint lag's unit: the file's bounding radius, as the viewer's (its whole rest pose).
        unit = joint_lag.lag_unit(new_objects)
        jointed = 0
        shells = 0
        built = set()
        name = os.path.basename(path)
        for obj, furs in found:
            # What a strands shell's view-ray column reads from the mesh (material.py).
            material.add_drift_attributes(obj.data, furs[0][2],
                                          fmt.mesh_length(fmt.fur_extras(obj.data), furs[0][2]))
            for _, fur_material, info, skin in furs:
                shells = max(shells, info.shells)
                # One fur material can serve several objects (one per skin material): build once.
                if fur_material.name in built:
                    continue
                built.add(fur_material.name)
                if info.format_version not in fmt.FORMAT_VERSIONS:
                    self.report({"WARNING"}, "furbake: %s is format version %d; this add-on knows %s" % (
                        name, info.format_version, fmt.FORMAT_VERSIONS))
                if skin is None and info.format_version >= 2 and not info.fur_colour_override:
                    self.report({"WARNING"}, "furbake: %s: no skin material found for %s; the fur "
                                             "takes shader_defaults.base_colour" % (name, fur_material.name))
                try:
                    material.build_fur_material(fur_material, info, obj.data, skin)
                except ValueError as e:
                    self.report({"WARNING"}, "furbake: %s: %s; the fur keeps the importer's material" % (
                        name, e))
                if self.shade_skin and skin is not None:
                    material.shade_skin(skin, info)
            info = furs[0][2]
            obj[render.SHELLS_KEY] = max(i.shells for _, _, i, _ in furs)
            obj["furbake_noise_kind"] = info.noise_kind
            obj["furbake_format_version"] = info.format_version
            if self.add_motion:
                motion.add_modifier(obj, info, fmt.mesh_length(fmt.fur_extras(obj.data), info))
                motion.bake_velocity(scene, obj)
                # A skinned object's fur also lags each joint, keyed from the pose now.
                if joint_lag.add_modifier(obj, unit) is not None:
                    joint_lag.bake(scene, obj)
                    jointed += 1

        if self.adjust_render_settings:
            render.apply(scene)
        gap = render.shortfall(scene)
        if gap is not None:
            self.report({"WARNING"}, "furbake: Cycles keeps %d transparent bounces; the fur needs %d "
                                     "or renders black (Render properties > furbake fur)" % (gap[1], gap[0]))
        self.report({"INFO"}, "furbake: %d fur object(s), up to %d shells%s" % (
            len(found), shells, ", %d lagging per joint" % jointed if jointed else ""))
        return {"FINISHED"}


class OBJECT_OT_furbake_bake_motion(bpy.types.Operator):
    """Keyframe the fur's lag from this object's animated motion, and from each of its bones'
    when an armature deforms it, over the scene's frame range"""

    bl_idname = "object.furbake_bake_motion"
    bl_label = "Update fur lag from animation"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        obj = context.object
        return obj is not None and motion.MODIFIER_NAME in obj.modifiers

    def execute(self, context):
        obj = context.object
        top = motion.bake_velocity(context.scene, obj)
        message = "furbake: lag keyed, the object's top speed %.3g units/s" % top
        mod = obj.modifiers.get(motion.JOINT_MODIFIER_NAME)
        # An object skinned since the import gets the joint lag, with its own radius as the unit.
        unit = mod[motion.socket_id(mod.node_group, "Lag Unit")] if mod and mod.node_group \
            else joint_lag.lag_unit([obj])
        if joint_lag.add_modifier(obj, unit) is not None:
            joints, keys = joint_lag.bake(context.scene, obj)
            message += "; per joint: %d joints, %d keys each" % (joints, keys) if keys else \
                "; per joint: %d joints, none moves" % joints
        self.report({"INFO"}, message)
        return {"FINISHED"}
