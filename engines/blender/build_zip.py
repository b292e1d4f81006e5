#!/usr/bin/env python3
"""Builds the installable add-on: engines/blender/dist/furbake_blender-VERSION.zip.

The zip holds the package folder `furbake_blender/` with `blender_manifest.toml` inside, so it
installs as a Blender 5 extension (Preferences > Get Extensions > Install from Disk) and, through
`bl_info`, as a legacy add-on (Preferences > Add-ons > Install from Disk). Deterministic: sorted
entries, fixed timestamps, no caches. usage: build_zip.py [OUTPUT.zip]
"""

import os
import re
import sys
import zipfile

HERE = os.path.dirname(os.path.abspath(__file__))
PACKAGE = "furbake_blender"


def version():
    text = open(os.path.join(HERE, PACKAGE, "blender_manifest.toml"), encoding="utf-8").read()
    return re.search(r'^version\s*=\s*"([^"]+)"', text, re.M).group(1)


def build(output):
    root = os.path.join(HERE, PACKAGE)
    files = []
    for folder, dirs, names in os.walk(root):
        dirs[:] = sorted(d for d in dirs if d != "__pycache__")
        files.extend(os.path.join(folder, n) for n in names if n.endswith((".py", ".toml")))
    os.makedirs(os.path.dirname(output), exist_ok=True)
    with zipfile.ZipFile(output, "w", zipfile.ZIP_DEFLATED) as z:
        for path in sorted(files):
            name = os.path.join(PACKAGE, os.path.relpath(path, root)).replace(os.sep, "/")
            info = zipfile.ZipInfo(name, date_time=(2026, 1, 1, 0, 0, 0))
            info.external_attr = 0o644 << 16
            info.compress_type = zipfile.ZIP_DEFLATED
            with open(path, "rb") as f:
                z.writestr(info, f.read())
    return output


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "dist", "%s-%s.zip" % (PACKAGE, version()))
    print(build(out))
