"""FORMAT.md's names, as Blender's glTF importer presents them, and the file's extras.

One place for every name the add-on reads from a furbake file. Blender's importer keeps the
glTF attribute names for `_`-prefixed attributes, names TEXCOORD_n "UVMap", "UVMap.001", ...,
COLOR_0 "Color", and stores glTF `extras` as custom properties of the mesh and material.
"""

# FORMAT.md "Vertex attributes".
LAYER = "_LAYER"
FUR_DIRECTION = "_FUR_DIRECTION"
FUR_MASK = "_FUR_MASK"
# TEXCOORD_0 (the input's UVs) and TEXCOORD_1 (x = layer copy, y = element kind).
UV_MAIN = "UVMap"
UV_LAYER_COPY = "UVMap.001"

# FORMAT.md "Extras": the key under mesh and `furbake_fur` material extras.
EXTRAS_KEY = "furbake"
FORMAT_VERSIONS = (1, 2)

NOISE_CLASSIC = "classic"
NOISE_STRANDS = "strands"

# FORMAT.md "shader_defaults": the fallback when a file lacks a key (the table's defaults for
# the constants; the length-relative ones are computed from `length`).
CONSTANT_DEFAULTS = {
    "density": 1.0,
    "movement_flip": (1.0, 1.0, 1.0),
    "sss_distortion": 0.5,
    "sss_intensity": 0.6,
    "shadow_colour": (0.2, 0.12, 0.08),
    "shadow_range": 1.0,
    "base_colour": (0.8, 0.5, 0.3),
    "specular_strength": 0.3,
    "specular_shift": 0.1,
    "roughness": 0.6,
}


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
        self.noise_kind = str(extras.get("noise_kind", NOISE_CLASSIC))
        given = extras.get("shader_defaults", {}) or {}
        d = dict(CONSTANT_DEFAULTS)
        d["gravity_force"] = 0.3 * self.length
        d["movement_scale"] = 0.5 * self.length
        for key, value in given.items():
            d[key] = tuple(value) if isinstance(value, (list, tuple)) else float(value)
        self.defaults = d

    def __getitem__(self, key):
        return self.defaults[key]
