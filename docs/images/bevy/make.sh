#!/bin/sh
# The pictures of README.md's "Use it in Bevy": the demo sphere and the shared alien (Kenney,
# CC0; ../shared/assets) baked with no flags, drawn by furbake-bevy's `screenshot` example
# beside `furbake view` under the same camera and a uniform sky of the preview's ambient.
#   sh docs/images/bevy/make.sh   (from the repository root, after cargo build --release and
#                                  cargo build --manifest-path engines/bevy/Cargo.toml --examples)
set -e
furbake=${FURBAKE:-target/release/furbake}
screenshot=${SCREENSHOT:-engines/bevy/target/debug/examples/screenshot}
sky=0.239,0.264,0.321   # furbake_bevy::preview::AMBIENT
out=docs/images/bevy
tmp=$(mktemp -d)
cp baked/demo_sphere.glb "$tmp/demo_sphere.glb"
"$furbake" bake ../shared/assets/alien.glb -o "$tmp/alien.glb" --quiet
for name in demo_sphere alien; do
  "$screenshot" "$tmp/$name.glb" "$out/${name}_bevy.png" --size 400x300 --camera 30,15 > /dev/null 2>&1
  "$furbake" view "$tmp/$name.glb" --screenshot "$out/${name}_viewer.png" --size 400x300 --camera 30,15 --sky $sky > /dev/null 2>&1
done
rm -rf "$tmp"
