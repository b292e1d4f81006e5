#!/bin/bash
# The parity table (README.md "Parity"): the same five cases drawn by furbake view (the
# reference), the three.js port (headless Chromium, tests/three/run.mjs), furbake-bevy (its
# `screenshot` example) and the Blender add-on (Cycles, tests/parity/blender.py), at one camera,
# one sun and one size, into docs/images/parity/CASE_PORT.png; then the figures of each port
# against the viewer (tests/parity.rs) are written into README.md's table.
#
#   bash tests/parity/make.sh        (from anywhere; under 3 min on 2 cores, most of it Cycles)
#
# Needs target/release/furbake (cargo build --release; $FURBAKE overrides), tests/setup.sh's
# three.js and Chromium, pip's bpy for python3, and the Bevy example
# (cargo build --manifest-path engines/bevy/Cargo.toml --example screenshot; $BEVY_SCREENSHOT
# overrides). A port whose tool is missing is skipped with a note and its column shows "—";
# its old pictures are removed, never kept. Cases: the demo sphere lit from the front (the
# default camera, 30,15, beside the sun at 40,35) and from behind (the camera at 220,15,
# facing the sun: the one sun stays where every port puts it), the Fox walking at 0.35 s
# (Walk, the joints' lag on), the alien, and the demo sphere at 3x its file's gravity.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cd "$root"
target=${CARGO_TARGET_DIR:-$root/target}
furbake=${FURBAKE:-$target/release/furbake}
bevy=${BEVY_SCREENSHOT:-$root/engines/bevy/target/debug/examples/screenshot}
python=${FURBAKE_BLENDER_PYTHON:-python3}
chromium=${FURBAKE_CHROMIUM:-/usr/bin/chromium}
size=${PARITY_SIZE:-192}
samples=${PARITY_SAMPLES:-16}
out=docs/images/parity
assets=${FURBAKE_ASSETS:-$root/../shared/assets}
[ -x "$furbake" ] || { echo "parity: no furbake at $furbake (cargo build --release)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
mkdir -p "$out"
rm -f "$out"/*.png

cp baked/demo_sphere.glb "$tmp/sphere.glb"
"$furbake" bake "$assets/Fox.glb" -o "$tmp/fox.glb" --length-rel 0.02 --shells 24 --quiet
"$furbake" bake "$assets/alien.glb" -o "$tmp/alien.glb" --quiet
# 3x the file's own gravity_force (FORMAT.md shader_defaults, scene units).
gravity=$("$python" - "$tmp/sphere.glb" <<'PY'
import json, struct, sys
b = open(sys.argv[1], "rb").read()
j = json.loads(b[20:20 + struct.unpack("<I", b[12:16])[0]])
print(3 * j["meshes"][0]["extras"]["furbake"]["shader_defaults"]["gravity_force"])
PY
)

# name  model  camera  animation  time  gravity (empty: the file's)
cases=(
  "sphere_front sphere 30,15 none 0 -"
  "sphere_back sphere 220,15 none 0 -"
  "fox_walk fox 30,15 Walk 0.35 -"
  "alien alien 30,15 none 0 -"
  "sphere_gravity3 sphere 30,15 none 0 $gravity"
)

# furbake view: the reference.
for c in "${cases[@]}"; do
  read -r name model camera anim t g <<<"$c"
  set_args=(); [ "$g" = - ] || set_args=(--set "gravity_force=$g")
  "$furbake" view "$tmp/$model.glb" --screenshot "$out/${name}_viewer.png" --size "${size}x${size}" \
    --camera "$camera" --animation "$anim" --time "$t" "${set_args[@]}" > /dev/null
done
echo "parity: furbake view done"

# three.js: one Chromium for every case.
if [ -x "$chromium" ] && [ -d engines/three/node_modules/three ] && [ -d tests/three/node_modules/puppeteer-core ]; then
  "$python" - "$tmp" "$size" "${cases[@]}" > "$tmp/plan.json" <<'PY'
import json, sys
tmp, size, cases = sys.argv[1], sys.argv[2], sys.argv[3:]
shots = []
for c in cases:
    name, model, camera, anim, t, g = c.split()
    q = {"size": f"{size}x{size}", "camera": camera, "skin": "furbake", "animation": anim, "time": t}
    if g != "-":
        q["set"] = [f"gravity_force={g}"]
    shots.append({"name": f"{name}_threejs", "model": f"{tmp}/{model}.glb", "query": q})
print(json.dumps({"shots": shots}))
PY
  node tests/three/run.mjs "$tmp/plan.json" --out "$tmp/three" --chromium "$chromium" > /dev/null
  cp "$tmp"/three/*_threejs.png "$out/"
  echo "parity: three.js done"
else
  echo "parity: three.js skipped (no Chromium at $chromium or no npm ci: bash tests/three/setup.sh)" >&2
fi

# Bevy.
if [ -x "$bevy" ]; then
  for c in "${cases[@]}"; do
    read -r name model camera anim t g <<<"$c"
    set_args=(); [ "$g" = - ] || set_args=(--set "gravity_force=$g")
    "$bevy" "$tmp/$model.glb" "$out/${name}_bevy.png" --size "${size}x${size}" --camera "$camera" \
      --animation "$anim" --time "$t" "${set_args[@]}" > "$tmp/bevy.log" 2>&1 \
      || { cat "$tmp/bevy.log" >&2; exit 1; }
  done
  echo "parity: Bevy done"
else
  echo "parity: Bevy skipped (no $bevy: cargo build --manifest-path engines/bevy/Cargo.toml --example screenshot)" >&2
fi

# Blender Cycles.
if "$python" -c "import bpy" 2> /dev/null; then
  for c in "${cases[@]}"; do
    read -r name model camera anim t g <<<"$c"
    extra=(); [ "$anim" = none ] || extra=("$anim" "$t")
    [ "$g" = - ] || extra+=(--gravity-scale 3)
    "$python" tests/parity/blender.py "$tmp/$model.glb" "$out/${name}_blender.png" "$size" "$samples" \
      "$camera" "${extra[@]}" > "$tmp/blender.log" 2>&1 || { cat "$tmp/blender.log" >&2; exit 1; }
  done
  echo "parity: Blender done"
else
  echo "parity: Blender skipped (no bpy for $python: pip install bpy)" >&2
fi

# The figures, into README.md (tests/parity.rs keeps them equal to the pictures).
FURBAKE_UPDATE_PARITY=1 cargo test --test parity --quiet > "$tmp/test.log" 2>&1 || { cat "$tmp/test.log" >&2; exit 1; }
echo "parity: README.md's table updated from $out"
