"""FORMAT.md's names, as Blender's glTF importer presents them, and the file's extras.

One place for every name the add-on reads from a furbake file: the glTF names are
format_names' (generated from furbake_core::format), spelled as the importer gives them by one
rule (`blender_attribute`). Blender 5's importer puts every
primitive of a glTF mesh into one Blender mesh (a material slot per material), keeps the glTF
attribute names for `_`-prefixed attributes (a VEC4 FLOAT one becomes a FLOAT_COLOR point
attribute: RGB = xyz, alpha = w, values unclamped; primitives without it read zeros), names
TEXCOORD_n "UVMap", "UVMap.001", ..., COLOR_0 "Color", and stores glTF `extras` as custom
properties of the mesh and material.
"""

import json
import struct

from . import format_names as names
from . import technique

# Every glTF name comes from format_names, generated from furbake_core::format (the FORMAT.md
# mirror) and checked by that crate's tests; the names below are derived from it.
ATTRIBUTES = names.ATTRIBUTES
V1_ATTRIBUTES = names.V1_ATTRIBUTES


def blender_attribute(gltf_name):
    """The name Blender's glTF importer gives a glTF attribute: TEXCOORD_n the UV map
    "UVMap" (n = 0) or "UVMap.00n", COLOR_0 the colour attribute "Color", any other (the
    custom `_`-prefixed ones) its glTF name."""
    if gltf_name.startswith("TEXCOORD_"):
        n = int(gltf_name[len("TEXCOORD_"):])
        base = "UVMap"
        return base if n == 0 else "%s.%03d" % (base, n)
    if gltf_name == ATTRIBUTES["COLOR_0"]:
        return "Color"
    return gltf_name


# FORMAT.md version 3, "Fur vertex attributes": the one custom attribute, the unit fur
# direction (0 on the skin's vertices, which do not have it). Version 2's was a VEC4 whose w
# copied the layer; both versions' layer is TEXCOORD_1.x.
FUR = blender_attribute(ATTRIBUTES["FUR"])
# Version 1's custom attributes (read for version-1 files).
LAYER = blender_attribute(V1_ATTRIBUTES["LAYER"])
FUR_DIRECTION = blender_attribute(V1_ATTRIBUTES["FUR_DIRECTION"])
FUR_MASK = blender_attribute(V1_ATTRIBUTES["FUR_MASK"])
# TEXCOORD_n as the importer names them. It stores V flipped (1 - v): a UV's y reads as 1 - Y
# in Blender (x unchanged), and a texture sampled at a flipped UV map is sampled right.
# TEXCOORD_0: version 1 the input's UVs; version 2 the fur UV (noise coordinates).
UV_MAIN = blender_attribute(ATTRIBUTES["TEXCOORD_0"])
# TEXCOORD_1: x = layer k / N, y = element kind (0 shell, 1 fin).
UV_LAYER_COPY = blender_attribute(ATTRIBUTES["TEXCOORD_1"])
# TEXCOORD_2 (version 2): x = length factor, y = density factor.
UV_FACTORS = blender_attribute(ATTRIBUTES["FUR_FACTORS"])
# TEXCOORD_3 (version 2): the skin's UV for its base colour texture.
UV_SKIN_COLOUR = blender_attribute(ATTRIBUTES["COLOUR_UV"])
# FORMAT.md "Extras": a file without reference_shells reads as 32.
DEFAULT_REFERENCE_SHELLS = names.DEFAULT_REFERENCE_SHELLS

# FORMAT.md "Extras": the key under mesh and `furbake_fur` material extras.
EXTRAS_KEY = names.EXTRAS_KEY
# The newest format version this add-on was written against (tests/format_ports.rs checks it
# is the format's newest: a new version needs the add-on's review); it reads every one from the
# oldest on.
WRITTEN_FOR_VERSION = 3
FORMAT_VERSIONS = tuple(range(names.OLDEST_FORMAT_VERSION, WRITTEN_FOR_VERSION + 1))
# FORMAT.md "Compressed files": `bake --compress` lists it in extensionsRequired; Blender 5's
# glTF importer cannot decode it.
EXT_MESHOPT_COMPRESSION = names.EXT_MESHOPT_COMPRESSION

NOISE_CLASSIC = names.NOISE_KINDS["CLASSIC"]
NOISE_STRANDS = names.NOISE_KINDS["STRANDS"]

# FORMAT.md "shader_defaults": the fallback when a file lacks a key is the technique's table
# (technique.DEFAULTS, generated from crates/furbake-technique), the length-relative ones
# computed from `length` (technique.PER_LENGTH).


def _plain(value):
    """IDProperty groups and arrays as plain Python dicts, lists and numbers."""
    if hasattr(value, "to_dict"):
        return value.to_dict()
    if hasattr(value, "to_list"):
        return value.to_list()
    return value


def fur_extras(id_block):
    """The `extras.furbake` object of a mesh or material, or None."""
    if id_block is None or EXTRAS_KEY not in id_block.keys():
        return None
    extras = _plain(id_block[EXTRAS_KEY])
    return extras if isinstance(extras, dict) else None


class FurInfo:
    """What the add-on needs from one fur primitive's extras, with FORMAT.md's defaults."""

    def __init__(self, extras):
        self.extras = extras
        self.format_version = int(extras.get("format_version", 1))
        self.shells = int(extras.get("shells", 0))
        self.length = float(extras.get("length", 0.0))
        self.reference_shells = int(extras.get("reference_shells", DEFAULT_REFERENCE_SHELLS))
        self.noise_kind = str(extras.get("noise_kind", NOISE_CLASSIC))
        # Version 2: the glTF index of the skin material the fur takes its colour from, and
        # whether --fur-colour replaced that colour (shader_defaults.base_colour).
        skin = extras.get("skin_material")
        self.skin_material = int(skin) if skin is not None else None
        self.fur_colour_override = bool(extras.get("fur_colour_override", False))
        given = extras.get("shader_defaults", {}) or {}
        d = dict(technique.DEFAULTS)
        for key, per_length in technique.PER_LENGTH.items():
            d[key] = per_length * self.length
        for key, value in given.items():
            d[key] = tuple(value) if isinstance(value, (list, tuple)) else float(value)
        self.defaults = d

    def __getitem__(self, key):
        return self.defaults[key]


def mesh_length(mesh_extras, info):
    """The fur's length in the mesh's own units. Version 2 records it per primitive (the
    file-level `length` is in scene units); version 1's `length` is in mesh units."""
    if mesh_extras is not None and int(mesh_extras.get("format_version", 1)) >= 2:
        lengths = [float(p["length"]) for p in (mesh_extras.get("primitives") or [])
                   if isinstance(p, dict) and "length" in p]
        if lengths:
            return max(lengths)
    return info.length


def gltf_document(path):
    """The glTF JSON of a .glb or .gltf file (None when it cannot be read)."""
    try:
        with open(path, "rb") as f:
            head = f.read(20)
            if head[:4] == b"glTF":
                length, kind = struct.unpack_from("<II", head, 12)
                if kind != 0x4E4F534A:  # "JSON"
                    return None
                return json.loads(f.read(length))
            return json.loads(head + f.read())
    except (OSError, ValueError, struct.error):
        return None


def unreadable_extensions(document):
    """The extensions the file requires that Blender's glTF importer cannot decode, of those
    a furbake bake may require (`--compress`: EXT_meshopt_compression)."""
    required = (document or {}).get("extensionsRequired") or []
    return [e for e in required if e == EXT_MESHOPT_COMPRESSION]


def material_names(document):
    """glTF material index -> the name Blender's importer gives it (before any .001 suffix)."""
    materials = (document or {}).get("materials") or []
    return {i: (m.get("name") or "Material_%d" % i) for i, m in enumerate(materials)}


def base_name(name):
    """A Blender datablock name without the ".001" suffix Blender adds on a clash."""
    stem, dot, tail = name.rpartition(".")
    return stem if dot and len(tail) == 3 and tail.isdigit() else name

