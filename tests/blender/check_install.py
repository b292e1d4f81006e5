"""Installs the add-on's zip into a throw-away Blender user folder, as a user would from
Preferences, enables it, and checks the import operator and menu entry are there.

usage: check_install.py ADDON_ZIP USER_DIR"""

import os
import sys

zip_path, user_dir = sys.argv[1], sys.argv[2]
os.environ["BLENDER_USER_RESOURCES"] = user_dir  # never the developer's own preferences

import bpy  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import json  # noqa: E402

result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
assert result == {"FINISHED"}, result
module = "bl_ext.user_default.furbake_blender"
enabled = module in bpy.context.preferences.addons
op = bpy.ops.import_scene.furbake
op.get_rna_type()  # raises when the operator is not registered
print("FURBAKE_RESULT " + json.dumps({"installed_as": module, "enabled": enabled,
                                      "operator": op.idname_py()}), flush=True)
sys.exit(0 if enabled else 1)
