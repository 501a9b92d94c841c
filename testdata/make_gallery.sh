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
  "$cp" -q "$input" "$@" -o "$work/$name.raw.png"
  oiiotool "$work/$name.raw.png" --pattern constant:color=1,1,1,1 320x180 4 --over \
    --ch R,G,B -o "$work/$name.png"
}
row() {  # row OUTPUT FRAMES...: frames side by side, 4 px apart
  local dst=$1
  shift
  local files=()
  for f in "$@"; do files+=("$work/$f.png"); done
  oiiotool "${files[@]}" --mosaic:pad=4 "${#files[@]}x1" -o "$out/$dst.png"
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

row before_after beauty comic
row passes outlines hatching dots
row looks paper comic print
row depth_adaptive wide_fixed wide_adaptive
ls -l "$out"
