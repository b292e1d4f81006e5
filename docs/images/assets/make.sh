#!/bin/sh
# The pictures of README.md's "Real assets": each shared model (../shared/assets; the Fox stays
# out of the repository) baked with no flags, then seen in three.js's stock GLTFLoader (the input
# as loaded, fur hidden, then the baked file as loaded) and in furbake's viewer.
#   sh docs/images/assets/make.sh        (from the repository root, after cargo build --release)
set -e
furbake=${FURBAKE:-target/release/furbake}
shared=../shared/assets
out=docs/images/assets
tmp=$(mktemp -d)
for pair in alien:alien.glb speeder:speeder/craft_speederD.gltf alligator:alligator.obj; do
  name=${pair%%:*}
  "$furbake" bake "$shared/${pair#*:}" -o "$tmp/$name.glb" --quiet
  node tests/stock/render.mjs "$tmp/$name.glb" --out "$tmp/$name" --size 320 --modes stock,skin --view front > /dev/null
  cp "$tmp/$name/skin.png" "$out/${name}_input_threejs.png"
  cp "$tmp/$name/stock.png" "$out/${name}_fur_threejs.png"
  "$furbake" view "$tmp/$name.glb" --screenshot "$out/${name}_fur_viewer.png" --size 320x320 --camera 30,15 > /dev/null 2>&1
done
rm -rf "$tmp"
