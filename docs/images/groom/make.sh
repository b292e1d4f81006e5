#!/bin/sh
# The pictures of README.md's "Styling the fur", all in furbake's viewer: the shared Fox (its
# authors are credited in README.md) baked with no flags and combed down, the demo sphere calm
# and in a gusting wind at three times, and strands fur without and with clumps.
#   sh docs/images/groom/make.sh        (from the repository root, after cargo build --release)
set -e
furbake=${FURBAKE:-target/release/furbake}
out=docs/images/groom
tmp=$(mktemp -d)
view() { "$furbake" view "$@" > /dev/null 2>&1; }

# Combing: the Fox's flank, as baked with no flags and combed down at full strength.
"$furbake" bake ../shared/assets/Fox.glb -o "$tmp/fox.glb" --quiet
"$furbake" bake ../shared/assets/Fox.glb -o "$tmp/fox_combed.glb" --quiet --comb down --comb-strength 1
for f in fox fox_combed; do
  view "$tmp/$f.glb" --screenshot "$out/$f.png" --size 320x320 --camera 60,10,150 --animation none
done

# Wind: long strands fur, seen from the side, calm and then in a 1 Hz gusting wind along +X.
"$furbake" bake -o "$tmp/sphere.glb" --quiet --length-rel 0.15 --noise strands
view "$tmp/sphere.glb" --screenshot "$out/wind_calm.png" --size 240x240 --camera 0,0,3.6
for t in 0.0 0.4 0.8; do
  view "$tmp/sphere.glb" --screenshot "$out/wind_$t.png" --size 240x240 --camera 0,0,3.6 --time "$t" \
    --set wind_strength=0.2 --set wind_gust_hz=1 --set wind_turbulence_scale=0.5
done

# Clumps: the same strands fur at --clump 0 and 0.8, close up.
for c in 0 0.8; do
  "$furbake" bake -o "$tmp/clump_$c.glb" --quiet --noise strands --length-rel 0.05 --clump "$c"
  view "$tmp/clump_$c.glb" --screenshot "$out/clump_$c.png" --size 320x320 --camera 30,15,2.1
done
rm -rf "$tmp"
