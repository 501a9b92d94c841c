#!/usr/bin/env bash
# Make the README gallery from the committed testdata, with the tool
# itself; oiiotool only lays the frames out on white paper.
#   testdata/make_gallery.sh [BUILD_DIR]
set -eu
cd "$(dirname "$0")/.."
build=${1:-build}
cp="$build/comicpass"
out=testdata/gallery
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"
shapes=testdata/blender/shapes.exr wide=testdata/blender/wide.exr

frame() {  # frame NAME INPUT ARGS...: render, then flatten over white
  local name=$1 input=$2
  shift 2
  # The small frames at the looks' pixel sizes, as a full frame looks.
  "$cp" -q "$input" --set size.mode=pixels "$@" -o "$work/$name.raw.png"
  local size
  size=$(oiiotool --info "$work/$name.raw.png" | sed -E 's/.*: +([0-9]+) x +([0-9]+),.*/\1x\2/')
  oiiotool "$work/$name.raw.png" --pattern constant:color=1,1,1,1 "$size" 4 --over \
    --ch R,G,B -o "$work/$name.png"
}
row() {  # row OUTPUT FRAMES...: frames side by side, 4 px apart
  local dst=$1
  shift
  local files=()
  for f in "$@"; do files+=("$work/$f.png"); done
  # No command history in the committed image: it names this machine's
  # temporary files.
  oiiotool --nosoftwareattrib "${files[@]}" --mosaic:pad=4 "${#files[@]}x1" \
    --eraseattrib Software --eraseattrib Exif:ImageHistory -o "$out/$dst.png"
}

frame beauty "$shapes" --passes flat --set flat.base=beauty
frame comic "$shapes"
frame outlines "$shapes" --passes flat,outline
frame hatching "$shapes" --passes flat,shade
frame dots "$shapes" --passes flat,dots --set dots.spec_threshold=0.05 --set dots.gain=3
frame paper "$shapes" --look paper
frame print "$shapes" --look print
frame wide_fixed "$wide" --set outline.depth_adaptive=false
frame wide_adaptive "$wide"

# A dolly from 8 m to 4 m (frames 1, 3, 6 of testdata/blender/motion),
# Phong-lit: the default layout keeps its pitch and stays on the surfaces;
# UV space's lines grow with the objects.
for f in 1 3 6; do
  frame "dolly_object_$f" "testdata/blender/motion/dolly_000$f.exr" \
    --set light.source=phong --set light.threshold=0.7
  frame "dolly_uv_$f" "testdata/blender/motion/dolly_000$f.exr" \
    --set light.source=phong --set light.threshold=0.7 --set shade.space=uv
done

# An orbit, 3° a frame (all six frames of testdata/blender/motion/orbit),
# cut to the ball and the box and shown at twice the size: the hatching
# turns with the objects instead of sliding over them.
for f in 1 2 3 4 5 6; do
  frame "orbit_$f" "testdata/blender/motion/orbit_000$f.exr" \
    --set light.source=phong --set light.threshold=0.7
  oiiotool "$work/orbit_$f.png" --cut 120x72+64+36 --resize:filter=box 240x144 \
    -o "$work/orbit_zoom_$f.png"
done

row before_after beauty comic
row passes outlines hatching dots
row looks paper comic print
row depth_adaptive wide_fixed wide_adaptive
row dolly_object dolly_object_1 dolly_object_3 dolly_object_6
row dolly_uv dolly_uv_1 dolly_uv_3 dolly_uv_6
row orbit orbit_zoom_1 orbit_zoom_2 orbit_zoom_3 orbit_zoom_4 orbit_zoom_5 orbit_zoom_6
ls -l "$out"
