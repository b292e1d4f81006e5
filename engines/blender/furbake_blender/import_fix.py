"""Work-around for Blender 5.0's glTF importer bug with several custom attributes.

`io_scene_gltf2.blender.imp.mesh.do_primitives` appends one array per `_`-prefixed attribute
in the order the primitive lists them, but later walks the attributes through a Python `set`,
whose order follows the string hash (PYTHONHASHSEED). With two or more custom attributes in
one mesh (format version 1's `_LAYER` and `_FUR_DIRECTION`; in version 2, whose fur has the one
`_FUR`, an input skin with a custom attribute of its own) the arrays are paired with the wrong
names on some seeds: shapes clash and the import aborts, or values land in the wrong attribute.

The importer creates that set with the name `set` looked up in its module's globals. For the
duration of one import, `ordered_custom_attributes()` binds that name to a set that iterates
in insertion order, which is exactly the order the arrays were appended in. Nothing else in
that module uses `set`; the original binding (none: the builtin) is restored afterwards.
"""

import contextlib
import importlib

IMPORTER_MESH_MODULE = "io_scene_gltf2.blender.imp.mesh"


class InsertionOrderedSet:
    """The part of `set`'s interface the importer uses, iterating in insertion order."""

    def __init__(self, iterable=()):
        self._items = dict.fromkeys(iterable)

    def update(self, *iterables):
        for iterable in iterables:
            self._items.update(dict.fromkeys(iterable))

    def add(self, item):
        self._items[item] = None

    def __contains__(self, item):
        return item in self._items

    def __iter__(self):
        return iter(self._items)

    def __len__(self):
        return len(self._items)

    def __repr__(self):
        return "InsertionOrderedSet(%r)" % list(self._items)


@contextlib.contextmanager
def ordered_custom_attributes():
    """Within the block, the glTF importer pairs custom attributes with their own arrays.

    Yields True when the importer module was found and patched."""
    try:
        module = importlib.import_module(IMPORTER_MESH_MODULE)
    except ImportError:
        yield False
        return
    missing = object()
    previous = module.__dict__.get("set", missing)
    module.set = InsertionOrderedSet
    try:
        yield True
    finally:
        if previous is missing:
            del module.set
        else:
            module.set = previous
